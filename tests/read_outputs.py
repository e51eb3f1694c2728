"""Reads a run's analysis outputs with independent readers: pyarrow for the Parquet tables,
VTK's own XML reader for the .vtp/.pvd series. Usage: python3 read_outputs.py OUT_DIR RUN_JSON.

Checks columns, row counts and a few values against the run's own summary (RUN_JSON is the
`dragnet run --json` output). Exits non-zero with a message on the first failure."""
import json
import math
import sys
from pathlib import Path

import pyarrow.parquet as pq
import vtk

out = Path(sys.argv[1])
run = json.loads(Path(sys.argv[2]).read_text())


def check(cond, msg):
    if not cond:
        print(f"FAIL: {msg}")
        sys.exit(1)


drag = pq.read_table(out / "drag.parquet")
frames = pq.read_table(out / "frames.parquet")
fabric = pq.read_table(out / "fabric.parquet")

for col in ["step", "t", "x_intruder", "fd_contact", "fd_total", "fd_total_mean", "kinetic_energy"]:
    check(col in drag.column_names, f"drag.parquet lacks {col}")
check(drag.num_rows == run["series_rows"], f"drag rows {drag.num_rows} != {run['series_rows']}")
check(frames.num_rows == run["snapshots"], f"frames rows {frames.num_rows} != {run['snapshots']}")
check(fabric.num_rows == 3 * 11 * run["snapshots"], f"fabric rows {fabric.num_rows}")
for t in (drag, frames, fabric):
    for f in t.schema:
        check(f.metadata and b"doc" in f.metadata, f"column {f.name} has no doc")
file_meta = pq.ParquetFile(out / "drag.parquet").metadata.metadata
check(file_meta[b"dragnet.source"].decode() == run["analyze"]["artifact"],
      "file metadata does not name the analysis artefact")

fd = drag.column("fd_total").to_pylist()
check(all(v >= 0 for v in fd), "negative |F_D|")
t = drag.column("t").to_pylist()
window = run["roi_window"]
means = [m for m, tt in zip(drag.column("fd_total_mean").to_pylist(), t) if window[0] <= tt <= window[1]]
ours = sum(means) / len(means)
check(abs(ours - run["analyze"]["fd_total"]["mean"]) < 1e-12 * max(1.0, ours),
      f"ROI mean from the table {ours} != analyze's {run['analyze']['fd_total']['mean']}")

nets = set(fabric.column("network").to_pylist())
regions = set(fabric.column("region").to_pylist())
check(nets == {"all", "bearing", "dissipative"}, f"networks {nets}")
check(regions == {"all", "roi", "I", "II", "III", "IV", "V", "VI", "VII", "VIII", "IX"}, f"regions {regions}")
rows = fabric.to_pylist()
for r in rows:
    if r["n"] > 0:
        check(r["z"] >= 2.0 - 1e-12, f"Z = {r['z']} < 2 for non-rattlers")
        check(0 <= r["rho"] <= r["z"] + 1e-12, f"rho {r['rho']} outside [0, Z]")
    else:
        check(math.isnan(r["z"]), "empty network should have NaN Z")

vdir = out / "vtk"
grains = sorted(vdir.glob("grains_*.vtp"))
contacts = sorted(vdir.glob("contacts_*.vtp"))
check(len(grains) > 0 and len(grains) == len(contacts), "no VTK frames")
n_grains = None
for g, c in zip(grains, contacts):
    rd = vtk.vtkXMLPolyDataReader()
    rd.SetFileName(str(g))
    rd.Update()
    poly = rd.GetOutput()
    pd = poly.GetPointData()
    for name in ["radius", "velocity", "force", "id", "kind", "stuck"]:
        check(pd.GetArray(name) is not None, f"{g.name} lacks {name}")
    check(poly.GetNumberOfVerts() == poly.GetNumberOfPoints(), "one vertex per point")
    lo, hi = pd.GetArray("radius").GetRange()
    check(abs(lo - 0.002) < 1e-12 and abs(hi - 0.008) < 1e-12, f"radius range {lo}, {hi}")
    n_grains = poly.GetNumberOfPoints() - 1
    rc = vtk.vtkXMLPolyDataReader()
    rc.SetFileName(str(c))
    rc.Update()
    lines = rc.GetOutput()
    net = lines.GetCellData().GetArray("network")
    check(net is not None and lines.GetNumberOfLines() > 0, f"{c.name} has no contacts")
    vals = {int(net.GetValue(k)) for k in range(net.GetNumberOfTuples())}
    check(vals <= {0, 1, 2} and 1 in vals and 0 in vals, f"network labels {vals}")
pvd = (vdir / "grains.pvd").read_text()
check(pvd.count("<DataSet") == len(grains), "pvd entries")
print(f"ok: {drag.num_rows} drag rows, {frames.num_rows} frames, {fabric.num_rows} fabric rows, "
      f"{len(grains)} VTK frames of {n_grains} grains")

figs = out / "figures"
names = ["fig1c_network", "fig2a_drag", "fig3a_rho", "fig3b_z", "fig4a_rho", "fig4b_z",
         "fig5_rho_regions", "fig6_z_regions"]
for n in names:
    png = (figs / f"{n}.png").read_bytes()
    check(png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000, f"{n}.png is not a real PNG")
    svg = (figs / f"{n}.svg").read_text()
    check(svg.lstrip().startswith("<svg") and "</svg>" in svg, f"{n}.svg is not SVG")
print(f"ok: {len(names)} figures as PNG and SVG")

chains = pq.read_table(out / "chains.parquet")
creep = pq.read_table(out / "chain_creep.parquet")
for col in ["chain", "t_select", "orientation", "length", "t_break", "broke", "creep_duration"]:
    check(col in chains.column_names, f"chains.parquet lacks {col}")
check(set(creep.column("chain").to_pylist()) <= set(range(chains.num_rows)), "creep rows name unknown chains")
check(all(n >= 15 for n in chains.column("length").to_pylist()), "a chain shorter than 15 grains")
print(f"ok: {chains.num_rows} tracked chains, {creep.num_rows} creep rows")
