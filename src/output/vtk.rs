//! VTK XML PolyData (`.vtp`, raw appended binary, UInt64 headers) and `.pvd` collections for
//! ParaView: grains as vertices with radius, velocity, force, id and stuck flag (the intruder
//! is the last point, kind 3), contacts as lines with force magnitude and network label.

use std::fmt::Write as _;
use std::path::Path;

use crate::analysis::fabric::{Body, Frame, Network};

/// Per-grain values written beside the geometry of a frame.
#[derive(Debug, Clone, Default)]
pub struct GrainFields {
    /// Velocity (m/s).
    pub velocity: Vec<[f64; 2]>,
    /// Total force (N).
    pub force: Vec<[f64; 2]>,
    /// Basal stuck flag.
    pub stuck: Vec<bool>,
    /// Kind (0 small, 1 large, 2 listed).
    pub kind: Vec<u8>,
}

enum Data {
    F64(Vec<f64>),
    I32(Vec<i32>),
    I64(Vec<i64>),
    U8(Vec<u8>),
}

impl Data {
    fn type_name(&self) -> &'static str {
        match self {
            Data::F64(_) => "Float64",
            Data::I32(_) => "Int32",
            Data::I64(_) => "Int64",
            Data::U8(_) => "UInt8",
        }
    }
    fn bytes(&self) -> Vec<u8> {
        match self {
            Data::F64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Data::I32(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Data::I64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Data::U8(v) => v.clone(),
        }
    }
}

struct Writer {
    xml: String,
    blob: Vec<u8>,
}

impl Writer {
    fn array(&mut self, name: &str, comps: usize, data: Data) {
        let offset = self.blob.len();
        let _ = writeln!(
            self.xml,
            r#"        <DataArray type="{}" Name="{name}" NumberOfComponents="{comps}" format="appended" offset="{offset}"/>"#,
            data.type_name()
        );
        let bytes = data.bytes();
        self.blob.extend((bytes.len() as u64).to_le_bytes());
        self.blob.extend(bytes);
    }
}

fn finish(mut w: Writer, path: &Path) -> std::io::Result<()> {
    w.xml
        .push_str("  </PolyData>\n  <AppendedData encoding=\"raw\">\n   _");
    let mut out = w.xml.into_bytes();
    out.extend(w.blob);
    out.extend(b"\n  </AppendedData>\n</VTKFile>\n");
    std::fs::write(path, out)
}

fn header(n_points: usize, n_verts: usize, n_lines: usize) -> String {
    format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <PolyData>\n    <Piece NumberOfPoints=\"{n_points}\" NumberOfVerts=\"{n_verts}\" NumberOfLines=\"{n_lines}\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n"
    )
}

/// Writes the grains (and the intruder) of a frame as vertices.
pub fn write_grains(frame: &Frame, fields: &GrainFields, path: &Path) -> std::io::Result<()> {
    let n = frame.x.len();
    let np = n + 1;
    let mut w = Writer {
        xml: header(np, np, 0),
        blob: Vec::new(),
    };
    let mut pts = Vec::with_capacity(3 * np);
    for p in frame.x.iter().chain(std::iter::once(&frame.intruder)) {
        pts.extend([p[0], p[1], 0.0]);
    }
    w.xml.push_str("      <PointData Scalars=\"radius\">\n");
    let mut radius = frame.radius.clone();
    radius.push(frame.intruder_radius);
    w.array("radius", 1, Data::F64(radius));
    let vec3 = |v: &[[f64; 2]]| -> Vec<f64> {
        v.iter()
            .chain(std::iter::once(&[0.0, 0.0]))
            .flat_map(|a| [a[0], a[1], 0.0])
            .collect()
    };
    w.array("velocity", 3, Data::F64(vec3(&fields.velocity)));
    w.array("force", 3, Data::F64(vec3(&fields.force)));
    w.array("id", 1, Data::I64((0..np as i64).collect()));
    let mut kind = fields.kind.clone();
    kind.push(3);
    w.array("kind", 1, Data::U8(kind));
    let mut stuck: Vec<u8> = fields.stuck.iter().map(|&s| s as u8).collect();
    stuck.push(0);
    w.array("stuck", 1, Data::U8(stuck));
    w.xml.push_str("      </PointData>\n      <Points>\n");
    w.array("Points", 3, Data::F64(pts));
    w.xml.push_str("      </Points>\n      <Verts>\n");
    w.array("connectivity", 1, Data::I64((0..np as i64).collect()));
    w.array("offsets", 1, Data::I64((1..=np as i64).collect()));
    w.xml.push_str("      </Verts>\n    </Piece>\n");
    finish(w, path)
}

/// Writes the contacts of a frame as lines between centres, with |F| (N) and the network
/// label (0 dissipative, 1 bearing, 2 wall) as cell data. Wall contacts end at the wall.
pub fn write_contacts(frame: &Frame, labels: &[Network], path: &Path) -> std::io::Result<()> {
    let mut pts = Vec::new();
    let mut mag = Vec::new();
    let mut net = Vec::new();
    for (c, l) in frame.contacts.iter().zip(labels) {
        let a = frame.x[c.i as usize];
        let b = match c.partner {
            Body::Grain(j) => frame.x[j as usize],
            Body::Intruder => frame.intruder,
            Body::Wall(_) => {
                let r = frame.radius[c.i as usize];
                [a[0] - c.n[0] * r, a[1] - c.n[1] * r]
            }
        };
        pts.extend([a[0], a[1], 0.0, b[0], b[1], 0.0]);
        mag.push(c.magnitude());
        net.push(match l {
            Network::Dissipative => 0,
            Network::Bearing => 1,
            Network::Wall => 2,
        });
    }
    let nl = mag.len();
    let mut w = Writer {
        xml: header(2 * nl, 0, nl),
        blob: Vec::new(),
    };
    w.xml.push_str("      <CellData Scalars=\"force\">\n");
    w.array("force", 1, Data::F64(mag));
    w.array("network", 1, Data::I32(net));
    w.xml.push_str("      </CellData>\n      <Points>\n");
    w.array("Points", 3, Data::F64(pts));
    w.xml.push_str("      </Points>\n      <Lines>\n");
    w.array("connectivity", 1, Data::I64((0..2 * nl as i64).collect()));
    w.array(
        "offsets",
        1,
        Data::I64((1..=nl as i64).map(|k| 2 * k).collect()),
    );
    w.xml.push_str("      </Lines>\n    </Piece>\n");
    finish(w, path)
}

/// Writes a `.pvd` collection of (time, file name) pairs.
pub fn write_pvd(entries: &[(f64, String)], path: &Path) -> std::io::Result<()> {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (t, f) in entries {
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{t:?}\" part=\"0\" file=\"{f}\"/>"
        );
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    std::fs::write(path, s)
}
