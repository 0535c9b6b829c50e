//! Property test: `read_obj(write_obj(m)) == m` for random meshes in canonical form.

use luxel_geometry::{Attribute, FaceRange, PolyMesh, PolyMeshParts, NO_INDEX};
use luxel_io::obj::{read_obj, write_obj};
use luxel_math::{Normal3, Point2, Point3, Rgb};
use proptest::prelude::*;

fn finite() -> impl Strategy<Value = f32> {
    // Any finite f32, subnormals and -0.0 included: the writer's shortest form must read
    // back to the same bits.
    any::<f32>().prop_filter("finite", |v| v.is_finite())
}

fn ranges(num_faces: usize) -> impl Strategy<Value = Vec<FaceRange>> {
    prop::collection::vec(("[a-z][a-z0-9_ ]{0,6}[a-z]|", 0..=num_faces as u32), 0..4).prop_map(
        |mut v| {
            v.sort_by_key(|(_, s)| *s);
            v.into_iter()
                .map(|(name, start)| FaceRange { name, start })
                .collect()
        },
    )
}

prop_compose! {
    fn mesh()(
        nv in 1usize..40, nt in 0usize..10, nn in 0usize..10, nf in 0usize..25,
        attr in 0u8..4, seed in any::<u64>()
    )(
        positions in prop::collection::vec((finite(), finite(), finite()), nv),
        extra in prop::collection::vec((finite(), finite(), finite(), finite()), nv),
        uvs in prop::collection::vec((finite(), finite()), nt),
        normals in prop::collection::vec((finite(), finite(), finite()), nn),
        faces in prop::collection::vec(prop::collection::vec((0..nv as u32, 0..nt.max(1) as u32 + 1, 0..nn.max(1) as u32 + 1), 3..7), nf),
        lines in prop::collection::vec(prop::collection::vec(0..nv as u32, 2..5), 0..3),
        points in prop::collection::vec(0..nv as u32, 0..4),
        objects in ranges(nf), groups in ranges(nf), smoothing in ranges(nf), materials in ranges(nf),
        libs in prop::collection::vec("[a-z]{1,6}\\.mtl", 0..3),
        nt in Just(nt), nn in Just(nn), attr in Just(attr), _seed in Just(seed),
    ) -> PolyMesh {
        let mut m = PolyMeshParts {
            positions: positions.into_iter().map(|(x, y, z)| Point3::new(x, y, z)).collect(),
            ..PolyMeshParts::default()
        };
        match attr {
            1 => m.weights = Some(extra.iter().map(|e| e.0).collect()),
            2 => m.colors = Some(extra.iter().map(|e| Rgb::new(e.0, e.1, e.2)).collect()),
            3 => {
                m.colors = Some(extra.iter().map(|e| Rgb::new(e.0, e.1, e.2)).collect());
                m.alphas = Some(extra.iter().map(|e| e.3).collect());
            }
            _ => {}
        }
        let mut cuv = Vec::new();
        let mut cn = Vec::new();
        for f in &faces {
            let corners: Vec<u32> = f.iter().map(|c| c.0).collect();
            m.push_face(&corners);
            for &(_, t, n) in f {
                // The last value of each range means "no attribute at this corner".
                cuv.push(if (t as usize) < nt { t } else { NO_INDEX });
                cn.push(if (n as usize) < nn { n } else { NO_INDEX });
            }
        }
        // OBJ's form: an attribute is per corner when the file has values or indices for it.
        let uv_values: Vec<Point2> = uvs.into_iter().map(|(u, v)| Point2::new(u, v)).collect();
        if !uv_values.is_empty() {
            m.uvs = Attribute::PerCorner { values: uv_values, indices: cuv };
        }
        let normal_values: Vec<Normal3> =
            normals.into_iter().map(|(x, y, z)| Normal3::new(x, y, z)).collect();
        if !normal_values.is_empty() {
            m.normals = Attribute::PerCorner { values: normal_values, indices: cn };
        }
        for l in &lines {
            m.push_line(l);
        }
        m.points = points;
        m.objects = objects;
        m.groups = groups;
        m.smoothing_groups = smoothing;
        m.materials = materials;
        m.material_libs = libs;
        PolyMesh::from_parts(m).unwrap()
    }
}

fn bits(m: &PolyMesh) -> Vec<u32> {
    let mut v = Vec::new();
    v.extend(
        m.positions()
            .iter()
            .flat_map(|p| [p.x, p.y, p.z])
            .map(f32::to_bits),
    );
    v.extend(
        m.uvs()
            .values()
            .iter()
            .flat_map(|p| [p.x, p.y])
            .map(f32::to_bits),
    );
    v.extend(
        m.normals()
            .values()
            .iter()
            .flat_map(|p| [p.x, p.y, p.z])
            .map(f32::to_bits),
    );
    v.extend(m.weights().into_iter().flatten().map(|w| w.to_bits()));
    v.extend(
        m.colors()
            .into_iter()
            .flatten()
            .flat_map(|c| [c.r, c.g, c.b])
            .map(f32::to_bits),
    );
    v.extend(m.alphas().into_iter().flatten().map(|a| a.to_bits()));
    v
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn obj_write_then_read_is_identity(m in mesh()) {
        let mut out = Vec::new();
        write_obj(&m, &mut out).unwrap();
        let back = read_obj(&out).map_err(|e| TestCaseError::fail(format!("{e}\n{}", String::from_utf8_lossy(&out))))?;
        prop_assert!(back.warnings.is_empty());
        // Bitwise equality of every float (so -0.0 and 0.0 are told apart), then the rest.
        prop_assert_eq!(bits(&back.mesh), bits(&m));
        prop_assert_eq!(back.mesh, m);
    }
}
