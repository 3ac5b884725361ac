//! A small software rasterizer for the verification map: orthographic views
//! with a z-buffer, flat Lambert shading from a head light and Gouraud
//! interpolation of the vertex colours, rendered at twice the size and box
//! filtered for anti-aliasing. No GPU and no window, so it runs in CI.

use std::path::Path;

/// An 8-bit RGB image, rows top to bottom.
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
}

const BACKGROUND: [f32; 3] = [46.0, 52.0, 64.0];
const SUPERSAMPLE: usize = 2;

/// Views around the vertical (y) axis: (azimuth, elevation) in degrees. Four
/// azimuths 90 degrees apart see every side of a closed object.
const VIEWS: [(f64, f64); 4] = [(30.0, 20.0), (120.0, 20.0), (210.0, 20.0), (300.0, -20.0)];

/// Render the mesh from [`VIEWS`], side by side, each `size` x `size` pixels.
pub fn render_views(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    colors: &[[u8; 3]],
    size: u32,
) -> Image {
    let size = size.max(16);
    let n = VIEWS.len() as u32;
    let mut img = Image {
        width: size * n,
        height: size,
        rgb: vec![0; (size * n * size * 3) as usize],
    };
    let (center, radius) = bounding_sphere(positions);
    for (v, &(az, el)) in VIEWS.iter().enumerate() {
        let tile = render_one(
            positions,
            triangles,
            colors,
            center,
            radius,
            az,
            el,
            size as usize,
        );
        for y in 0..size as usize {
            let dst = (y * img.width as usize + v * size as usize) * 3;
            let src = y * size as usize * 3;
            img.rgb[dst..dst + size as usize * 3]
                .copy_from_slice(&tile[src..src + size as usize * 3]);
        }
    }
    img
}

fn bounding_sphere(p: &[[f64; 3]]) -> ([f64; 3], f64) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for q in p {
        for k in 0..3 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    let c = [
        (lo[0] + hi[0]) / 2.0,
        (lo[1] + hi[1]) / 2.0,
        (lo[2] + hi[2]) / 2.0,
    ];
    let r = p.iter().map(|q| dist(*q, c)).fold(0.0, f64::max);
    (c, if r > 0.0 && r.is_finite() { r } else { 1.0 })
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    dot(sub(a, b), sub(a, b)).sqrt()
}
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    if n > 0.0 {
        [a[0] / n, a[1] / n, a[2] / n]
    } else {
        a
    }
}

#[allow(clippy::too_many_arguments)]
fn render_one(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    colors: &[[u8; 3]],
    center: [f64; 3],
    radius: f64,
    az_deg: f64,
    el_deg: f64,
    size: usize,
) -> Vec<u8> {
    let (az, el) = (az_deg.to_radians(), el_deg.to_radians());
    // Camera frame: `back` points from the object towards the viewer.
    let back = [el.cos() * az.sin(), el.sin(), el.cos() * az.cos()];
    let right = unit(cross([0.0, 1.0, 0.0], back));
    let up = cross(back, right);
    // Light from over the viewer's left shoulder.
    let light = unit([
        back[0] + 0.4 * up[0] - 0.3 * right[0],
        back[1] + 0.4 * up[1] - 0.3 * right[1],
        back[2] + 0.4 * up[2] - 0.3 * right[2],
    ]);
    let s = size * SUPERSAMPLE;
    let scale = s as f64 / (2.0 * radius * 1.04);
    let half = s as f64 / 2.0;
    let screen: Vec<[f64; 3]> = positions
        .iter()
        .map(|&p| {
            let d = sub(p, center);
            [
                half + dot(d, right) * scale,
                half - dot(d, up) * scale,
                dot(d, back),
            ]
        })
        .collect();
    let mut depth = vec![f32::NEG_INFINITY; s * s];
    let mut color = vec![BACKGROUND; s * s];
    for t in triangles {
        let [a, b, c] = t.map(|i| screen[i as usize]);
        let area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        if area.abs() < 1e-12 {
            continue;
        }
        let n = unit(cross(
            sub(positions[t[1] as usize], positions[t[0] as usize]),
            sub(positions[t[2] as usize], positions[t[0] as usize]),
        ));
        // Two-sided: the map must read the same whatever the orientation.
        let shade = (0.28 + 0.72 * dot(n, light).abs()) as f32;
        let col = t.map(|i| {
            colors
                .get(i as usize)
                .copied()
                .unwrap_or([255, 255, 255])
                .map(|c| c as f32 * shade)
        });
        let x0 = a[0].min(b[0]).min(c[0]).floor().max(0.0) as usize;
        let x1 = (a[0].max(b[0]).max(c[0]).ceil() as isize).min(s as isize - 1);
        let y0 = a[1].min(b[1]).min(c[1]).floor().max(0.0) as usize;
        let y1 = (a[1].max(b[1]).max(c[1]).ceil() as isize).min(s as isize - 1);
        if x1 < 0 || y1 < 0 {
            continue;
        }
        for y in y0..=y1 as usize {
            let py = y as f64 + 0.5;
            for x in x0..=x1 as usize {
                let px = x as f64 + 0.5;
                // Barycentric weights from edge functions; the sign of `area`
                // makes both windings fill.
                let w0 = ((b[0] - px) * (c[1] - py) - (b[1] - py) * (c[0] - px)) / area;
                let w1 = ((c[0] - px) * (a[1] - py) - (c[1] - py) * (a[0] - px)) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let z = (w0 * a[2] + w1 * b[2] + w2 * c[2]) as f32;
                let k = y * s + x;
                if z > depth[k] {
                    depth[k] = z;
                    let (w0, w1, w2) = (w0 as f32, w1 as f32, w2 as f32);
                    color[k] =
                        [0, 1, 2].map(|ch| w0 * col[0][ch] + w1 * col[1][ch] + w2 * col[2][ch]);
                }
            }
        }
    }
    // Box filter down to the output size.
    let mut out = vec![0u8; size * size * 3];
    let norm = (SUPERSAMPLE * SUPERSAMPLE) as f32;
    for y in 0..size {
        for x in 0..size {
            let mut acc = [0.0f32; 3];
            for dy in 0..SUPERSAMPLE {
                for dx in 0..SUPERSAMPLE {
                    let c = color[(y * SUPERSAMPLE + dy) * s + x * SUPERSAMPLE + dx];
                    for ch in 0..3 {
                        acc[ch] += c[ch];
                    }
                }
            }
            for ch in 0..3 {
                out[(y * size + x) * 3 + ch] = (acc[ch] / norm).round().clamp(0.0, 255.0) as u8;
            }
        }
    }
    out
}

/// Write an image as an 8-bit RGB PNG.
pub fn write_png(path: &Path, img: &Image) -> Result<(), String> {
    let name = path.display().to_string();
    let file = std::fs::File::create(path).map_err(|e| format!("{name}: cannot write: {e}"))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), img.width, img.height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc
        .write_header()
        .map_err(|e| format!("{name}: cannot write: {e}"))?;
    w.write_image_data(&img.rgb)
        .map_err(|e| format!("{name}: cannot write: {e}"))?;
    w.finish().map_err(|e| format!("{name}: cannot write: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tetrahedron_is_drawn_in_every_view() {
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let t = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]];
        let c = [
            [255, 0, 0],
            [255, 255, 255],
            [255, 255, 255],
            [255, 255, 255],
        ];
        let img = render_views(&p, &t, &c, 64);
        assert_eq!((img.width, img.height), (256, 64));
        for v in 0..4 {
            let covered = (0..64 * 64)
                .filter(|i| {
                    let (x, y) = (v * 64 + i % 64, i / 64);
                    let px = &img.rgb[(y * 256 + x) * 3..][..3];
                    px != BACKGROUND.map(|b| b as u8)
                })
                .count();
            assert!(covered > 400, "view {v} covers {covered} pixels");
        }
    }
}
