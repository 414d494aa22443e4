//! STL and OBJ files as robot descriptions ship them, and the broken ones a reader must refuse.

use std::path::{Path, PathBuf};

use signbot_mesh_io::{read_mesh, MeshError};

/// A unit tetrahedron: 4 vertices, 4 triangles.
const TETRA: [[f32; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
];
const FACES: [[usize; 3]; 4] = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];

struct Dir(PathBuf);

impl Dir {
    fn new(tag: &str) -> Self {
        let p = std::env::temp_dir().join(format!("signbot-mesh-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&p).unwrap();
        Self(p)
    }
    fn file(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn binary_stl(header: &[u8; 80], faces: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut out = header.to_vec();
    out.extend((faces.len() as u32).to_le_bytes());
    for f in faces {
        out.extend([0u8; 12]); // normal
        for v in f {
            for x in v {
                out.extend(x.to_le_bytes());
            }
        }
        out.extend([0u8; 2]);
    }
    out
}

fn tetra_faces() -> Vec<[[f32; 3]; 3]> {
    FACES.iter().map(|f| f.map(|i| TETRA[i])).collect()
}

fn ascii_stl() -> String {
    let mut s = String::from("solid tetra\n");
    for f in tetra_faces() {
        s.push_str("  facet normal 0 0 0\n    outer loop\n");
        for v in f {
            s.push_str(&format!("      vertex {} {} {}\n", v[0], v[1], v[2]));
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s + "endsolid tetra\n"
}

fn assert_tetrahedron(path: &Path) {
    let mesh = read_mesh(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(mesh.vertices.len(), 4, "shared vertices are merged");
    assert_eq!(mesh.triangles.len(), 4);
    assert_eq!(mesh.bounds(), Some(([0.0; 3], [1.0; 3])));
}

#[test]
fn binary_ascii_and_obj_tetrahedra_read_alike() {
    let d = Dir::new("alike");
    assert_tetrahedron(&d.file("a.stl", &binary_stl(&[b' '; 80], &tetra_faces())));
    // A binary STL whose header starts with "solid" (many exporters write one) is still binary.
    let mut header = [b' '; 80];
    header[..5].copy_from_slice(b"solid");
    assert_tetrahedron(&d.file("b.STL", &binary_stl(&header, &tetra_faces())));
    assert_tetrahedron(&d.file("c.stl", ascii_stl().as_bytes()));
    let obj = "# tetra\nmtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 1\n\
               f 1//1 3//1 2//1\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    assert_tetrahedron(&d.file("d.obj", obj.as_bytes()));
}

#[test]
fn obj_quads_are_triangulated_and_objects_joined() {
    let d = Dir::new("quads");
    let obj = "o a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\no b\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf 5 6 7\n";
    let mesh = read_mesh(&d.file("q.obj", obj.as_bytes())).unwrap();
    assert_eq!(mesh.triangles.len(), 3);
    assert_eq!(mesh.vertices.len(), 7);
    assert!(mesh.triangles.iter().flatten().all(|&i| (i as usize) < 7));
}

fn malformed(path: &Path) -> String {
    match read_mesh(path) {
        Err(e @ MeshError::Malformed { .. }) => e.to_string(),
        other => panic!("{}: {other:?}", path.display()),
    }
}

#[test]
fn truncated_and_lying_binary_stl_are_refused() {
    let d = Dir::new("trunc");
    let full = binary_stl(&[b' '; 80], &tetra_faces());
    let e = malformed(&d.file("t.stl", &full[..full.len() - 7]));
    assert!(e.contains("says 4 triangles"), "{e}");
    // A header claiming 4 billion triangles in a 134-byte file: refused before any allocation.
    let mut lying = full.clone();
    lying[80..84].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(malformed(&d.file("l.stl", &lying)).contains("4294967295"));
    assert!(malformed(&d.file("s.stl", b"tiny")).contains("not an STL"));
}

#[test]
fn non_finite_vertices_empty_meshes_and_bad_indices_are_refused() {
    let d = Dir::new("bad");
    let mut faces = tetra_faces();
    faces[2][1][0] = f32::NAN;
    assert!(malformed(&d.file("n.stl", &binary_stl(&[b' '; 80], &faces))).contains("not finite"));
    assert!(malformed(&d.file("e.stl", &binary_stl(&[b' '; 80], &[]))).contains("no triangles"));
    assert!(malformed(&d.file("e.obj", b"v 0 0 0\n")).contains("no triangles"));
    let e = malformed(&d.file("i.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"));
    assert!(e.contains("OBJ") || e.contains("vertex"), "{e}");
    assert!(malformed(&d.file(
        "x.stl",
        b"solid x\n facet normal 0 0 0\n outer loop\n vertex 0 0\n"
    ))
    .contains("STL"));
}

#[test]
fn other_formats_and_files_that_are_not_files_are_refused_by_name() {
    let d = Dir::new("formats");
    let e = read_mesh(&d.file("part.dae", b"<COLLADA/>")).unwrap_err();
    assert!(
        matches!(e, MeshError::Unsupported { .. }) && e.to_string().contains("convert"),
        "{e}"
    );
    let e = read_mesh(&d.file("part.ply", b"ply\n")).unwrap_err();
    assert!(e.to_string().contains(".ply"), "{e}");
    let folder = d.0.join("folder.stl");
    std::fs::create_dir_all(&folder).unwrap();
    assert!(matches!(read_mesh(&folder), Err(MeshError::Input(_))));
    assert!(matches!(
        read_mesh(Path::new("/dev/zero.stl")),
        Err(MeshError::Input(_))
    ));
}

/// Real meshes of robot descriptions (tests/fixtures/example-robot-data/README.md).
fn real(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/example-robot-data")
        .join(name)
}

#[test]
fn real_binary_stl_has_the_triangles_its_header_counts() {
    for name in ["panda_finger.stl", "falcon_floater.stl"] {
        let bytes = std::fs::read(real(name)).unwrap();
        let count = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
        let mesh = read_mesh(&real(name)).unwrap();
        assert_eq!(mesh.triangles.len(), count, "{name}");
        assert!(
            mesh.vertices.len() <= 3 * count && mesh.vertices.len() >= 4,
            "{name}"
        );
    }
    // Panda's collision finger is about 2 cm wide and 5 cm long.
    let (lo, hi) = read_mesh(&real("panda_finger.stl"))
        .unwrap()
        .bounds()
        .unwrap();
    let extent: Vec<f32> = (0..3).map(|i| hi[i] - lo[i]).collect();
    assert!(extent.iter().all(|&e| e > 0.005 && e < 0.1), "{extent:?}");
}

#[test]
fn real_ascii_stl_is_the_unit_cube_it_draws() {
    let mesh = read_mesh(&real("simple_humanoid_box.stl")).unwrap();
    assert_eq!(mesh.triangles.len(), 12);
    assert_eq!(mesh.vertices.len(), 8);
    assert_eq!(mesh.bounds(), Some(([-0.5; 3], [0.5; 3])));
}

#[test]
fn real_obj_reads_every_face() {
    let text = std::fs::read_to_string(real("laikago_thigh_mirror.obj")).unwrap();
    let vertices = text.lines().filter(|l| l.starts_with("v ")).count();
    // Every face of this file is a triangle.
    let faces = text.lines().filter(|l| l.starts_with("f ")).count();
    let mesh = read_mesh(&real("laikago_thigh_mirror.obj")).unwrap();
    assert_eq!(mesh.vertices.len(), vertices);
    assert_eq!(mesh.triangles.len(), faces);
}
