// Times OpenMesh reading a binary PLY into a TriMesh (the default
// TriMesh_ArrayKernelT, float positions): the median of N runs, each into a
// fresh mesh. Destruction is outside the timed region.
//
// usage: openmesh_read FILE.ply [RUNS]
// prints: vertices=V faces=F runs=N median_ms=M min_ms=m cpu_median_ms=C
// (median_ms is wall time; cpu_median_ms is this thread's CPU time, steadier on
// a shared machine.)
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

typedef OpenMesh::TriMesh_ArrayKernelT<> TriMesh;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s FILE.ply [RUNS]\n", argv[0]);
    return 2;
  }
  const char* path = argv[1];
  int runs = argc > 2 ? std::atoi(argv[2]) : 5;
  if (runs < 1) runs = 1;
  std::vector<double> ms, cpu;
  auto thread_ms = [] {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
  };
  size_t nv = 0, nf = 0;
  for (int i = 0; i < runs; ++i) {
    auto mesh = std::make_unique<TriMesh>();
    OpenMesh::IO::Options opt = OpenMesh::IO::Options::Binary;
    double c0 = thread_ms();
    auto t0 = std::chrono::steady_clock::now();
    bool ok = OpenMesh::IO::read_mesh(*mesh, path, opt);
    auto t1 = std::chrono::steady_clock::now();
    double c1 = thread_ms();
    if (!ok) {
      std::fprintf(stderr, "openmesh_read: cannot read %s\n", path);
      return 1;
    }
    nv = mesh->n_vertices();
    nf = mesh->n_faces();
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    cpu.push_back(c1 - c0);
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  };
  std::printf("vertices=%zu faces=%zu runs=%d median_ms=%.3f min_ms=%.3f cpu_median_ms=%.3f\n",
              nv, nf, runs, median(ms), *std::min_element(ms.begin(), ms.end()),
              median(cpu));
  return 0;
}
