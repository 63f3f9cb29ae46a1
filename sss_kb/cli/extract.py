"""`sss scene synth`, `sss preprocess` and `sss extract`: from a point cloud to a semantic model."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path


def _read(args):
    from extractors.io import read_cloud

    cloud = read_cloud(args.input, units=args.units)
    scaled = f" (x{cloud.unit_factor} to metres)" if cloud.unit_factor != 1 else ""
    print(f"read {len(cloud)} points from {args.input}{scaled}")
    return cloud


def cmd_synth(args) -> int:
    import time

    import numpy as np

    from extractors.io import write_cloud
    from extractors.synthetic import ScannerModel, synthetic_scan, write_ground_truth

    t0 = time.perf_counter()
    scan = synthetic_scan(points=args.points, seed=args.seed, size=args.size, scanners=args.scanners,
                          model=None if args.step is None else ScannerModel(angular_step_deg=args.step),
                          moved=args.moved, collapsed=tuple(args.collapse))
    out = Path(args.out)
    write_cloud(scan.cloud, out, processing={"stage": "synthetic scan", "params": scan.params})
    truth = out.with_suffix(".truth.json")
    write_ground_truth(scan, truth)
    counts = {int(k): int(v) for k, v in zip(*np.unique(scan.cloud.classification, return_counts=True), strict=True)}
    print(f"wrote {len(scan.cloud)} points to {out} and ground truth to {truth} in {time.perf_counter() - t0:.1f} s")
    print(f"  scanners: {len(scan.cloud.scanner_origins)}, angular step {scan.model.angular_step_deg:.4f} deg, "
          f"classes (ASPRS code: points) {counts}")
    if args.map:
        import json

        from extractors.synthetic.osm_map import scene_osm_map

        xml, map_truth = scene_osm_map(scan.scene, seed=args.seed)
        Path(args.map).write_bytes(xml)
        Path(f"{args.map}.truth.json").write_text(json.dumps(map_truth, indent=1))   # beside the scan's truth
        print(f"wrote the scene's OpenStreetMap map ({len(map_truth['buildings'])} buildings, "
              f"{sum(1 for b in map_truth['buildings'].values() if any(b['shift']))} shifted, "
              f"{len(map_truth['missing'])} missing, {len(map_truth['phantom'])} never built) to {args.map}")
    return 0


def cmd_preprocess(args) -> int:
    from extractors.io import write_cloud
    from extractors.params import PreprocessParams
    from extractors.preprocess import preprocess

    params = PreprocessParams(filter_radius=args.radius, min_neighbours=args.min_neighbours,
                              normal_radius=args.normal_radius, normal_neighbours=args.normal_neighbours,
                              min_normal_neighbours=args.min_normal_neighbours)
    cloud = _read(args)
    print("parameters: " + json.dumps(params.to_dict()))
    result = preprocess(cloud.xyz, params, origins=cloud.scanner_origins, scanner_index=cloud.scanner_index)
    record = {"stage": "preprocess", "source": str(args.input), "params": params.to_dict(), "stats": result.stats}
    write_cloud(result.kept_cloud(cloud), args.out, processing=record)
    st = result.stats
    print(f"radius filter kept {st['after_radius_filter']} of {st['input_points']} ({st['radius_filter_seconds']} s); "
          f"{st['without_normal']} without a normal dropped ({st['normals_seconds']} s)")
    print(f"wrote {st['kept_points']} points with normals to {args.out}")
    return 0


def progress_bar(quiet: bool):
    """A tqdm bar over the pipeline's stages, and the callback that moves it (None, None when quiet)."""
    if quiet:
        return None, None
    from tqdm import tqdm

    from extractors.params import STAGES

    bar = tqdm(total=len(STAGES), desc="extract", unit="stage", file=sys.stderr, leave=False)

    def progress(stage):
        bar.set_postfix_str(stage)
        if stage != STAGES[0]:
            bar.update(1)

    return bar, progress


def cmd_extract(args) -> int:
    from extractors.extract import extract
    from extractors.io import write_cloud
    from extractors.model import DAMAGE_STATES
    from extractors.terrain import TERRAIN_CLASSES

    setup = pipeline_setup(args)
    cloud = _read(args)
    params, choice = setup(cloud)
    print("parameters: " + json.dumps(params.to_dict()))
    bar, progress = progress_bar(args.quiet)
    try:
        ex = extract(cloud, params, progress=progress, profile=choice)
    finally:
        if bar is not None:
            bar.close()
    st = ex.model.stats
    print(f"kept {st['kept_points']} of {st['input_points']} points; classes "
          + ", ".join(f"{k} {v}" for k, v in st["points_per_class"].items()))
    print("objects: " + ", ".join(f"{k} {v}" for k, v in ex.model.counts()["objects"].items()))
    kinds = [o.kind for o in ex.model.objects if o.kind]
    if kinds:
        from extractors.kinds import KINDS

        print("kinds: " + ", ".join(f"{k} {kinds.count(k)}" for k in KINDS if k in kinds))
    if params.damage.enabled:
        states = [o.damage["state"] for o in ex.model.objects if o.damage]
        judged = sum(o.area_class == "building" for o in ex.model.objects)
        print(f"building damage (of {judged}): " + ", ".join(
            f"{s} {states.count(s)}" for s in DAMAGE_STATES) + f", not judged {judged - len(states)}")
    print(f"space cells ({params.space.cell:g} m): " + ", ".join(f"{k} {v}" for k, v in st["space"].items()))
    if st.get("terrain"):
        t = st["terrain"]
        print(f"terrain ({t['cell']:g} m, {t['shape'][1]} x {t['shape'][0]} cells): "
              + ", ".join(f"{k} {t[k]}" for k in TERRAIN_CLASSES))
    print("seconds: " + ", ".join(f"{k} {v}" for k, v in st["seconds"].items()))
    if args.out:
        ex.model.to_json(args.out)
        print(f"wrote the semantic model to {args.out}")
    if args.labels_out:
        record = {"stage": "extract", "source": str(args.input), "params": params.to_dict(),
                  "pipeline": ex.model.pipeline, "stats": st}
        kept = ex.labelled_cloud(cloud)
        write_cloud(kept, args.labels_out, processing=record)
        print(f"wrote {len(kept)} labelled points to {args.labels_out}")
    if args.figures:
        from extractors.evaluation import write_extraction_figures

        files = write_extraction_figures(args.figures, ex)
        print(f"wrote {len(files)} figures to {args.figures}")
    return 0


def _float_or_none(text: str):
    return None if text.lower() == "none" else float(text)


def override_flags(parser, params) -> None:
    """One --GROUP-NAME option per pipeline parameter, typed by its default."""
    for group in dataclasses.fields(params):
        obj = getattr(params, group.name)
        g = parser.add_argument_group(f"{group.name} parameters")
        for f in dataclasses.fields(obj):
            flag = f"--{group.name}-{f.name.replace('_', '-')}"
            default = getattr(obj, f.name)
            dest = f"set__{group.name}__{f.name}"
            doc = f"(default {default})"
            if isinstance(default, bool):
                g.add_argument(flag, dest=dest, action=argparse.BooleanOptionalAction, default=None, help=doc)
            elif default is None or isinstance(default, float):
                g.add_argument(flag, dest=dest, type=_float_or_none, default=None, metavar="X", help=doc)
            else:
                g.add_argument(flag, dest=dest, type=type(default), default=None, metavar="V", help=doc)


def _register_synth(sub) -> None:
    sc = sub.add_parser("scene", help="synthetic disaster scenes with ground truth")
    scsub = sc.add_subparsers(dest="scene_command", required=True, metavar="ACTION")
    sy = scsub.add_parser("synth", help="ray-cast a synthetic disaster scene like a terrestrial laser scanner")
    sy.add_argument("--out", required=True, metavar="FILE", help="output cloud (.las, .laz or .ply); the ground "
                    "truth goes next to it as FILE.truth.json")
    sy.add_argument("--points", type=int, default=1_000_000, help="points in the scan (default 1,000,000)")
    sy.add_argument("--seed", type=int, default=0, help="scene and noise seed (default 0)")
    sy.add_argument("--size", type=float, default=150.0, help="scene edge in metres (default 150)")
    sy.add_argument("--scanners", type=int, default=3, help="scanner positions (default 3)")
    sy.add_argument("--step", type=float, default=None, help="angular step in degrees (default: from --points)")
    sy.add_argument("--moved", type=int, default=0, metavar="K",
                    help="scan the same scene again from other stations near the same places (K = 1, 2, ...)")
    sy.add_argument("--collapse", type=int, action="append", default=[], metavar="INSTANCE",
                    help="the same scene with this building (its instance in FILE.truth.json) collapsed; repeatable")
    sy.add_argument("--map", metavar="FILE.osm", help="also the scene's OpenStreetMap map as OSM XML (its CRS "
                    "EPSG:32633), with some buildings a metre or two off, one missing and one never built; "
                    "which ones in FILE.osm.truth.json")
    sy.set_defaults(func=cmd_synth)


def _register_preprocess(sub) -> None:
    from extractors.params import PreprocessParams

    dp = PreprocessParams()
    pp = sub.add_parser("preprocess", help="radius filter and PCA normals; writes the kept points with normals")
    pp.add_argument("input", metavar="INPUT", help="LAS/LAZ, PLY, PCD, XYZ/PTS or E57")
    pp.add_argument("--out", required=True, metavar="OUT", help="output .las, .laz or .ply")
    pp.add_argument("--radius", type=float, default=dp.filter_radius,
                    help=f"radius filter radius in m (default {dp.filter_radius})")
    pp.add_argument("--min-neighbours", type=int, default=dp.min_neighbours,
                    help=f"drop points with fewer other points within --radius (default {dp.min_neighbours})")
    pp.add_argument("--normal-radius", type=float, default=dp.normal_radius,
                    help=f"largest neighbour distance for normals in m (default {dp.normal_radius})")
    pp.add_argument("--normal-neighbours", type=int, default=dp.normal_neighbours,
                    help=f"neighbours for normals (default {dp.normal_neighbours})")
    pp.add_argument("--min-normal-neighbours", type=int, default=dp.min_normal_neighbours,
                    help=f"fewer neighbours than this: no normal, point dropped (default {dp.min_normal_neighbours})")
    pp.add_argument("--units", default=None, help="input unit (m, ft, us-ft, cm, mm or metres per unit); "
                    "default: the LAS CRS unit, else metres")
    pp.set_defaults(func=cmd_preprocess)


def _register_extract(sub) -> None:
    ex = sub.add_parser("extract", help="point cloud to semantic model: filter, normals, space cells, area "
                        "classes, segments", description="Run the paper's pipeline on a point cloud. Every "
                        "parameter can be overridden with --GROUP-NAME; the values used are printed and saved.")
    ex.add_argument("input", metavar="INPUT", help="LAS/LAZ, PLY, PCD, XYZ/PTS or E57")
    ex.add_argument("--out", metavar="MODEL.json", help="write the semantic model as JSON")
    ex.add_argument("--labels-out", metavar="OUT.las", help="write the kept points with ASPRS classes "
                    "(2 ground, 6 building, 5 vegetation, 1 other), object ids and normals")
    ex.add_argument("--figures", metavar="DIR", help="write PNG figures (space cells, area classes on the 2D "
                    "and 3D grids, segments; top and perspective views)")
    ex.add_argument("--grid", choices=("2d", "3d"), help="area classification grid (default 3d)")
    pipeline_options(ex)
    ex.set_defaults(func=cmd_extract)


def pipeline_options(parser) -> None:
    """The options that set the pipeline's parameters and its progress bar (`sss extract`, `sss ingest`)."""
    from extractors.params import PROFILES, ExtractParams

    parser.add_argument("--profile", choices=("auto", *PROFILES), default="auto",
                        help="parameter set: auto (the default: terrestrial or airborne, chosen from the cloud's "
                        "scanner positions, returns and vertical surfaces, with cells from its density; it says "
                        "why), terrestrial (the paper's values) or airborne (larger radii and cells, ground as the "
                        "lowest surface); --GROUP-NAME options override it")
    parser.add_argument("--pipeline", metavar="PIPELINE.json", help="the stages' parameters from a pipeline file "
                        '({"pipeline": [{"stage": "preprocess", ...}, {"stage": "space", ...}, {"stage": "area", '
                        '...}, {"stage": "segment", ...}]}) or from a semantic model written by --out (the pipeline '
                        "it ran); --profile and --GROUP-NAME options apply on top")
    parser.add_argument("--units", default=None, help="input unit (m, ft, us-ft, cm, mm or metres per unit)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    override_flags(parser, ExtractParams())


def pipeline_setup(args):
    """The pipeline's parameters for a cloud, as a function ``setup(cloud) -> (params, choice)``: the pipeline
    file first, then the profile (auto: chosen from the cloud, printed with its reasons), then the flags;
    each later one wins. The file and the flags are checked now, before any cloud is read."""
    from extractors.extract import params_for
    from extractors.params import ExtractParams
    from extractors.pipeline import load_pipeline

    overrides = {k[5:].replace("__", "."): v for k, v in vars(args).items() if k.startswith("set__") and v is not None}
    if getattr(args, "grid", None):
        overrides["area.grid"] = args.grid
    base = load_pipeline(Path(args.pipeline)) if args.pipeline else ExtractParams()
    base.with_overrides(overrides)

    def setup(cloud):
        from extractors.scan_kind import choice_text

        params, choice = params_for(cloud, args.profile, base, overrides)
        print(choice_text(choice))
        return params, choice

    return setup


def register(sub) -> None:
    _register_synth(sub)
    _register_preprocess(sub)
    _register_extract(sub)
