fn load(file: &str) -> luxel_geometry::PolyMesh {
    let text = std::fs::read_to_string(format!("/work/shared/data/meshes/{file}")).unwrap();
    let mut mesh = luxel_geometry::PolyMesh::new();
    let mut face = Vec::new();
    for line in text.lines() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let c: Vec<f32> = words.take(3).map(|w| w.parse().unwrap()).collect();
                mesh.positions
                    .push(luxel_math::Point3::new(c[0], c[1], c[2]));
            }
            Some("f") => {
                face.clear();
                for w in words {
                    let i: i64 = w.split('/').next().unwrap().parse().unwrap();
                    let count = mesh.positions.len() as i64;
                    face.push((if i < 0 { count + i } else { i - 1 }) as u32);
                }
                mesh.push_face(&face);
            }
            _ => {}
        }
    }
    mesh
}
