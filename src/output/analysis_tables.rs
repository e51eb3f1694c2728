//! The tables and VTK files of an analysis: `drag.parquet`, `frames.parquet`,
//! `fabric.parquet`, `chains.parquet`, `chain_creep.parquet` and the ParaView frames.

use std::path::Path;

use crate::analysis::fabric;
use crate::analysis::frame_of;
use crate::analysis::tracking::{FRACTIONS, creep, creep_at, creep_onset};
use crate::artifact::{Analysis, Run};
use crate::artifact::{AnalyzeParams, FabricRow, FrameRow};
use crate::output::OutputError;
use crate::output::WriteError;
use crate::output::table::{Column, Table};
use crate::stages::analyze::roi_of;
use crate::stages::traverse;
use crate::store::Store;

/// Writes the analysis tables (`drag.parquet`, `frames.parquet`, `fabric.parquet`) to `dir`.
pub fn write_tables(
    run: &Run,
    analysis: &Analysis,
    dir: &Path,
    source: &str,
) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(|e| OutputError::new(dir, e))?;
    let s = &run.series;
    let f = |g: fn(&crate::artifact::SeriesRow) -> f64| Column::F64(s.iter().map(g).collect());
    let mut drag = Table::default();
    drag.push(
        "step",
        "step",
        Column::U64(s.iter().map(|r| r.step).collect()),
    )
    .push("t", "time since the traverse started (s)", f(|r| r.t))
    .push("x_intruder", "intruder centre x (m)", f(|r| r.x_intruder))
    .push(
        "fc_x",
        "contact force on the intruder, x (N)",
        f(|r| r.fc_x),
    )
    .push(
        "fc_y",
        "contact force on the intruder, y (N)",
        f(|r| r.fc_y),
    )
    .push("fd_contact", "|F_D,contact| at this step (N)", f(|r| r.fc))
    .push("fb_x", "intruder basal friction, x (N)", f(|r| r.fb_x))
    .push(
        "fd_total",
        "|F_D,contact + F_basal| at this step (N)",
        f(|r| r.ft),
    )
    .push(
        "fd_contact_mean",
        "mean |F_D,contact| since the previous row, every step (N)",
        f(|r| r.fc_mean),
    )
    .push(
        "fd_total_mean",
        "mean |F_D,total| since the previous row, every step (N)",
        f(|r| r.ft_mean),
    )
    .push(
        "contacts",
        "grain–grain contacts",
        Column::U32(s.iter().map(|r| r.contacts).collect()),
    )
    .push(
        "intruder_contacts",
        "grain–intruder contacts",
        Column::U32(s.iter().map(|r| r.intruder_contacts).collect()),
    )
    .push(
        "stuck_fraction",
        "fraction of grains stuck on the plate",
        f(|r| r.stuck_fraction),
    )
    .push(
        "kinetic_energy",
        "translational kinetic energy (J)",
        f(|r| r.kinetic_energy),
    )
    .push(
        "rotational_energy",
        "rotational kinetic energy (J)",
        f(|r| r.rotational_energy),
    )
    .push("max_overlap", "largest overlap (m)", f(|r| r.max_overlap));
    drag.write_parquet(&dir.join("drag.parquet"), source)?;

    let fr = &analysis.frames;
    let g = |h: fn(&FrameRow) -> f64| Column::F64(fr.iter().map(h).collect());
    let mut frames = Table::default();
    frames
        .push(
            "step",
            "step",
            Column::U64(fr.iter().map(|r| r.step).collect()),
        )
        .push("t", "time (s)", g(|r| r.t))
        .push("x_intruder", "intruder centre x (m)", g(|r| r.x_intruder))
        .push(
            "threshold",
            "mean pair-contact force, the bearing threshold (N)",
            g(|r| r.threshold),
        )
        .push(
            "contacts",
            "pair contacts",
            Column::U32(fr.iter().map(|r| r.contacts).collect()),
        )
        .push(
            "bearing",
            "bearing contacts",
            Column::U32(fr.iter().map(|r| r.bearing).collect()),
        )
        .push(
            "reach",
            "L: intruder centre to the farthest grain centre of its bearing component (m)",
            g(|r| r.reach),
        )
        .push(
            "reach_edge",
            "L to that grain's far edge (m)",
            g(|r| r.reach_edge),
        )
        .push(
            "cavity_area_small",
            "cavity area, first probe (m^2)",
            g(|r| r.cavity_small[0]),
        )
        .push(
            "cavity_length_small",
            "cavity length behind the intruder, first probe (m)",
            g(|r| r.cavity_small[1]),
        )
        .push(
            "cavity_width_small",
            "cavity width, first probe (m)",
            g(|r| r.cavity_small[2]),
        )
        .push(
            "cavity_area_large",
            "cavity area, second probe (m^2)",
            g(|r| r.cavity_large[0]),
        )
        .push(
            "cavity_length_large",
            "cavity length, second probe (m)",
            g(|r| r.cavity_large[1]),
        )
        .push(
            "cavity_width_large",
            "cavity width, second probe (m)",
            g(|r| r.cavity_large[2]),
        );
    frames.write_parquet(&dir.join("frames.parquet"), source)?;

    let cell = run.scene.cell.expect("validated");
    let names: Vec<&str> = fabric::regions(cell.lx, cell.ly)
        .iter()
        .map(|r| r.name)
        .collect();
    let fb = &analysis.fabric;
    let h = |k: fn(&FabricRow) -> f64| Column::F64(fb.iter().map(k).collect());
    let mut fab = Table::default();
    fab.push(
        "step",
        "step",
        Column::U64(fb.iter().map(|r| r.step).collect()),
    )
    .push("t", "time (s)", h(|r| r.t))
    .push(
        "network",
        "all, bearing or dissipative",
        Column::Str(
            fb.iter()
                .map(|r| ["all", "bearing", "dissipative"][r.network as usize].to_string())
                .collect(),
        ),
    )
    .push(
        "region",
        "all, roi or I..IX (Fig. 1b, row-major from the top left)",
        Column::Str(
            fb.iter()
                .map(|r| names[r.region as usize].to_string())
                .collect(),
        ),
    )
    .push(
        "n",
        "non-rattlers (>= 2 contacts of the network)",
        Column::U32(fb.iter().map(|r| r.fabric.n).collect()),
    )
    .push("z", "Z = tr R, contacts per non-rattler", h(|r| r.fabric.z))
    .push(
        "rho",
        "rho = R1 - R2, contact anisotropy",
        h(|r| r.fabric.rho),
    )
    .push(
        "angle",
        "principal direction of R (rad)",
        h(|r| r.fabric.angle),
    );
    fab.write_parquet(&dir.join("fabric.parquet"), source)?;
    write_chain_tables(run, analysis, dir, source)
}

/// Writes VTK series of every `every`-th stored state of `run` into `dir/vtk`: grains
/// (`grains_NNNNN.vtp`) and contacts with their network labels (`contacts_NNNNN.vtp`), each
/// with a `.pvd` collection for ParaView. Returns the number of frames written.
pub fn write_vtk(
    store: &Store,
    run: &Run,
    dir: &Path,
    every: usize,
    params: AnalyzeParams,
) -> Result<usize, WriteError> {
    use crate::output::vtk;
    let out = dir.join("vtk");
    std::fs::create_dir_all(&out).map_err(|e| OutputError::new(&out, e))?;
    let packing: crate::artifact::Packing = store.load::<crate::artifact::Packing>(&run.packing)?;
    let mut grains_pvd = Vec::new();
    let mut contacts_pvd = Vec::new();
    for (k, snap) in run.snapshots.iter().enumerate().step_by(every.max(1)) {
        let mut world = traverse::world_at(store, run, snap)?;
        world.evaluate_forces();
        let frame = frame_of(&world);
        let (labels, _) = fabric::split(&frame, params.split, &roi_of(run));
        let fields = crate::output::vtk::GrainFields {
            velocity: world.kin.iter().map(|k| k.v).collect(),
            force: world.kin.iter().map(|k| k.f).collect(),
            stuck: world.stuck.clone(),
            kind: packing.bodies.kind.clone(),
        };
        let g = format!("grains_{k:05}.vtp");
        let c = format!("contacts_{k:05}.vtp");
        let io = |e: std::io::Error| OutputError::new(&out, e);
        vtk::write_grains(&frame, &fields, &out.join(&g)).map_err(io)?;
        vtk::write_contacts(&frame, &labels, &out.join(&c)).map_err(io)?;
        grains_pvd.push((snap.t, g));
        contacts_pvd.push((snap.t, c));
    }
    let io = |e: std::io::Error| OutputError::new(&out, e);
    vtk::write_pvd(&grains_pvd, &out.join("grains.pvd")).map_err(io)?;
    vtk::write_pvd(&contacts_pvd, &out.join("contacts.pvd")).map_err(io)?;
    Ok(grains_pvd.len())
}

/// Writes `chains.parquet` (one row per tracked chain) and `chain_creep.parquet` (ΔS_k/d_g of
/// every grain of every chain at 25, 50, 75 and 100 % of its life).
pub fn write_chain_tables(
    run: &Run,
    analysis: &Analysis,
    dir: &Path,
    source: &str,
) -> Result<(), OutputError> {
    let c = &analysis.chains;
    let t_c = 0.5 * (run.scene.grains.small_diameter + run.scene.grains.large_diameter)
        / run.scene.traverse.v0;
    let onset: Vec<f64> = c
        .iter()
        .map(|t| creep_onset(t).unwrap_or(f64::NAN))
        .collect();
    let mut t = Table::default();
    t.push(
        "chain",
        "chain index",
        Column::U32((0..c.len() as u32).collect()),
    )
    .push(
        "t_select",
        "selection time t_f (s)",
        Column::F64(c.iter().map(|t| t.t_select).collect()),
    )
    .push(
        "orientation",
        "parallel, transverse or oblique",
        Column::Str(
            c.iter()
                .map(|t| orientation_name(t.orientation).into())
                .collect(),
        ),
    )
    .push(
        "length",
        "grains in the chain",
        Column::U32(c.iter().map(|t| t.grains.len() as u32).collect()),
    )
    .push(
        "t_break",
        "last time the chain was present, t_b (s)",
        Column::F64(c.iter().map(|t| t.t_break).collect()),
    )
    .push(
        "broke",
        "1 if it broke within the replay window",
        Column::U32(c.iter().map(|t| t.broke as u32).collect()),
    )
    .push(
        "t_onset",
        "first time grain 1 moved 0.01 d_g (s; NaN if never)",
        Column::F64(onset.clone()),
    )
    .push(
        "creep_duration",
        "t_b - t_onset (s); NaN if it broke before grain 1 crept",
        Column::F64(c.iter().zip(&onset).map(|(t, o)| creep(t, *o)).collect()),
    )
    .push(
        "creep_over_tc",
        "creep duration over t_c = d_g/V0",
        Column::F64(
            c.iter()
                .zip(&onset)
                .map(|(t, o)| creep(t, *o) / t_c)
                .collect(),
        ),
    );
    t.write_parquet(&dir.join("chains.parquet"), source)?;
    let (mut chain, mut k, mut frac, mut ds) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (i, track) in c.iter().enumerate() {
        for f in FRACTIONS {
            if let Some(d) = creep_at(track, f) {
                for (g, v) in d.iter().enumerate() {
                    chain.push(i as u32);
                    k.push(g as u32 + 1);
                    frac.push(f);
                    ds.push(*v);
                }
            }
        }
    }
    let mut t = Table::default();
    t.push("chain", "chain index (chains.parquet)", Column::U32(chain))
        .push("k", "grain label, 1 touches the intruder", Column::U32(k))
        .push(
            "fraction",
            "fraction of the chain's life",
            Column::F64(frac),
        )
        .push(
            "ds",
            "displacement since selection over d_g",
            Column::F64(ds),
        );
    t.write_parquet(&dir.join("chain_creep.parquet"), source)
}

fn orientation_name(o: crate::analysis::chains::Orientation) -> &'static str {
    match o {
        crate::analysis::chains::Orientation::Parallel => "parallel",
        crate::analysis::chains::Orientation::Transverse => "transverse",
        crate::analysis::chains::Orientation::Oblique => "oblique",
    }
}
