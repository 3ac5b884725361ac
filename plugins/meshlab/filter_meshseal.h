/* meshseal filter plugin for MeshLab 2020.09: generate a key, seal the current mesh
 * with a fragile watermark, verify it blindly and show the tampered vertices.
 * Built against an installed MeshLab by make-prefix.sh (see README.md). */
#ifndef FILTER_MESHSEAL_H
#define FILTER_MESHSEAL_H

#include <common/interfaces.h>

class FilterMeshsealPlugin : public QObject, public MeshFilterInterface {
    Q_OBJECT
    MESHLAB_PLUGIN_IID_EXPORTER(MESH_FILTER_INTERFACE_IID)
    Q_INTERFACES(MeshFilterInterface)

public:
    enum { FP_GENERATE_KEY, FP_SEAL, FP_VERIFY };

    FilterMeshsealPlugin();

    QString pluginName() const override;
    QString filterName(FilterIDType filter) const override;
    QString filterInfo(FilterIDType filter) const override;
    FilterClass getClass(QAction* a) override;
    FILTER_ARITY filterArity(QAction* a) const override;
    int getRequirements(QAction* a) override;
    int getPreConditions(QAction* a) const override;
    int postCondition(QAction* a) const override;
    void initParameterSet(QAction* a, MeshDocument& md, RichParameterList& par) override;
    void initParameterSet(QAction* a, MeshModel& m, RichParameterList& par) override;
    bool applyFilter(QAction* filter, MeshDocument& md, const RichParameterList& par, vcg::CallBackPos* cb) override;

private:
    bool generateKey(const RichParameterList& par);
    bool seal(MeshDocument& md, const RichParameterList& par, vcg::CallBackPos* cb);
    bool verify(MeshDocument& md, const RichParameterList& par, vcg::CallBackPos* cb);
    bool fail(const QString& message);
};

#endif
