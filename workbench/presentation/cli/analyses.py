"""The analysis commands: eig, crossings, simulate, verify, cycles, tolerance, robust, map and study."""

from __future__ import annotations

from pathlib import Path

from workbench.errors import InputError
from workbench.presentation.cli.outputs import _after_commit, _atomic_write_text, _figure, _progress, _show


def _cmd_eig(args, design) -> dict:
    from workbench.linear.eigen import eigenvalues_at

    pe = eigenvalues_at(design, args.u_ratio, T_C=args.tc)
    _show(args, pe.text(), lambda: pe.plot().figure)
    return pe.to_dict()


def _cmd_crossings(args, design) -> dict:
    from workbench.bifurcation.normal_form import with_normal_forms
    from workbench.linear.crossings import find_crossings

    cs, nfs = with_normal_forms(find_crossings(design, T_C=args.tc))
    if args.json_path != "-":
        print(cs.text())
    out = cs.to_dict()
    out["crossings"] = [nf.to_dict() for nf in nfs]  # the contract's keys and more
    return out


_STATE_INDEX = {"theta": 0, "w": 1, "q": 2, "z": 3, "z_I": 4}


def _parse_disturbance(text: str, n: int = 4) -> list[float]:
    """STATE=VALUE[,...] -> the initial state (n = 5 adds z_I, m s, with integral action)."""
    x0 = [0.0] * n
    names = "theta (rad), w (m/s), q (rad/s), z (m)" + (", z_I (m s)" if n == 5 else "")
    for part in text.split(","):
        name, sep, val = part.partition("=")
        name = name.strip()
        if not sep or name not in _STATE_INDEX or _STATE_INDEX[name] >= n:
            raise InputError(f"expected STATE=VALUE[,...] with STATE one of {names}",
                             source="--disturbance", value=text)
        try:
            v = float(val)
        except ValueError:
            raise InputError("values must be numbers", source="--disturbance", value=text) from None
        import math

        if not math.isfinite(v) or (name == "theta" and abs(v) >= math.pi / 2):
            raise InputError("must be finite (and |theta| < pi/2)", source="--disturbance", value=text)
        x0[_STATE_INDEX[name]] = v
    return x0


def _cmd_simulate(args, design) -> dict:
    from workbench.timedomain.simulate import simulate

    x0 = _parse_disturbance(args.disturbance, design.n_gains)
    if abs(x0[3]) >= args.depth_limit:
        raise InputError(f"initial |z| must be below the depth limit {args.depth_limit:g} m",
                         source="--disturbance", value=args.disturbance)
    if args.speed_profile is not None:
        return _fly(args, design, x0)
    try:
        r = simulate(design, 1.0 if args.u_ratio is None else args.u_ratio, T_C=args.tc, x0=x0, duration=args.duration,
                     drag=not args.no_drag, depth_limit=args.depth_limit)
    except InputError as exc:
        if exc.key == "duration":
            raise InputError(exc.reason, source="--duration", value=args.duration) from None
        if exc.key == "x0":
            raise InputError(exc.reason, source="--disturbance", value=args.disturbance) from None
        raise
    _show(args, r.text(), lambda: r.plot().figure)
    return r.to_dict(series=args.series)


def _fly(args, design, x0) -> dict:
    """``simulate --speed-profile``: the nonlinear model through the speed changes."""
    from workbench.timedomain.profile import fly_profile, parse_speed_profile

    for given, option in ((args.u_ratio, "--u-ratio"), (args.tc, "--tc")):
        if given is not None:
            raise InputError("a speed profile sets the speed, and flies the design's own gains; give one or the "
                             "other", source=option, value=given)
    profile = parse_speed_profile(args.speed_profile, design.U0)
    try:
        r = fly_profile(design, profile, x0=x0, hold=args.duration, drag=not args.no_drag,
                        depth_limit=args.depth_limit)
    except InputError as exc:
        where = {"profile": ("--speed-profile", args.speed_profile), "hold": ("--duration", args.duration),
                 "x0": ("--disturbance", args.disturbance)}.get(exc.key)
        if where is None:
            raise
        raise InputError(exc.reason, source=where[0], value=where[1]) from None
    _show(args, r.text(), lambda: r.plot().figure)
    return r.to_dict(series=args.series)


def _cmd_verify(args, design) -> dict:
    import json as _json

    from workbench.bifurcation.maps import bifurcation_map
    from workbench.linear.eigen import eigen_sweep
    from workbench.paper.verification import amplitude_response, eigen_tables
    from workbench.presentation.plots import plot_l1

    out = Path(args.out_dir)
    T_C = design.T_C if args.tc is None else args.tc
    from workbench.paper.settings import VERIFY_FULL, VERIFY_QUICK

    s = VERIFY_QUICK if args.quick else VERIFY_FULL
    tables = eigen_tables(design, T_C=args.tc, duration=s.table_duration)
    amp = amplitude_response(design, T_C=args.tc, n_sim=s.amplitude_speeds, orbit_steps=s.amplitude_orbit_steps,
                             duration=s.amplitude_duration)
    sweep = eigen_sweep(design, T_C=args.tc)
    bmap = bifurcation_map(design)
    files = {"tables.json": tables.to_dict(), "amplitude.json": amp.to_dict(),
             "rootlocus.json": sweep.to_dict(), "l1.json": bmap.to_dict()}
    for name, obj in files.items():
        _atomic_write_text(out / name, _json.dumps(obj, indent=2, allow_nan=False) + "\n")
    _atomic_write_text(out / "tables.txt", tables.text() + "\n")
    _figure(lambda: plot_l1(bmap).figure, out / "l1.png")
    _figure(lambda: amp.plot().figure, out / "amplitude.png")
    _figure(lambda: sweep.plot().figure, out / "rootlocus.png")
    if args.json_path != "-":
        print(tables.text())
        _after_commit(f"written to {out}: " + ", ".join(list(files) + ["tables.txt", "l1.png", "amplitude.png",
                                                                "rootlocus.png"]))
    return {"design": design.to_dict(), "T_C": T_C, "tables": tables.to_dict(),
            "files": sorted(list(files) + ["tables.txt", "l1.png", "amplitude.png", "rootlocus.png"])}


def _cmd_cycles(args, design) -> dict:
    from workbench.bifurcation.cycles import cycle_branches, cycle_branches_in_T_C

    if args.along_tc is not None:
        if args.tc is not None:
            raise InputError("give either --tc (branches in U/U0 at one T_C') or --along-tc (branches in "
                             "T_C' at one U/U0), not both", source="--along-tc", value=args.along_tc)
        cb = cycle_branches_in_T_C(design, args.along_tc, drag=not args.no_drag,
                                   max_amplitude_deg=args.max_amplitude)
    else:
        cb = cycle_branches(design, args.tc, drag=not args.no_drag, max_amplitude_deg=args.max_amplitude)
    _show(args, cb.text(), lambda: cb.plot().figure)
    return cb.to_dict()


def _cmd_tolerance(args, design) -> dict:
    from workbench.timedomain.tolerance import disturbance_tolerance

    if not 1 <= args.speeds <= 60:
        raise InputError("must be a whole number from 1 to 60", source="--speeds", value=args.speeds)
    with _progress() as bar:
        tol = disturbance_tolerance(design, args.tc, n_speeds=args.speeds, duration=args.duration, progress=bar)
    _show(args, tol.text(), lambda: tol.plot().figure)
    return tol.to_dict()


def _cmd_margins(args, design) -> dict:
    from workbench.linear.loop_margins import loop_margins

    if not 8 <= args.speeds <= 4000:
        raise InputError("must be a whole number from 8 to 4000", source="--speeds", value=args.speeds)
    lm = loop_margins(design, n_interval=args.speeds)
    _show(args, lm.text(), lambda: lm.plot().figure)
    return lm.to_dict()


def _cmd_robust(args, design) -> dict:
    from workbench.linear.robust import robust_interval
    from workbench.model.vehicles.vehicle import BAND_KEYS

    names = None
    if args.coefficients is not None:
        names = [x.strip() for x in args.coefficients.split(",") if x.strip()]
        for k in names:
            if k not in BAND_KEYS:
                raise InputError(f"unknown coefficient; allowed: {', '.join(BAND_KEYS)}", source="--coefficients",
                                 value=k)
        if not names or len(set(names)) != len(names):
            raise InputError("give each band name once, separated by commas", source="--coefficients",
                             value=args.coefficients)
    if not 1 <= args.max_cells <= 10_000_000:
        raise InputError("must be a whole number from 1 to 10000000", source="--max-cells", value=args.max_cells)
    if args.decay_per_length and args.decay is None:
        raise InputError("needs --decay SIGMA (1/s at U0)", source="--decay-per-length", value=True)
    if args.sweep is None:
        if args.point != 0:
            raise InputError("needs --sweep SPEC (the design point of a sweep)", source="--point", value=args.point)
        r = robust_interval(design, coefficients=names, scale=1.0 if args.scale is None else args.scale,
                            max_cells=args.max_cells, decay=args.decay or 0.0, decay_per_u=args.decay_per_length)
    else:
        r = _robust_beside_sweep(args, names)
    _show(args, r.text(), lambda: r.plot().figure)
    return r.to_dict()


def _robust_beside_sweep(args, names):
    """``robust --sweep SPEC``: the proof over the sweep's box at one of its design
    points, with the sweep's sampled P(stable) beside it."""
    from workbench.linear.robust import robust_interval
    from workbench.presentation.cli.workflows import _run_sweep
    from workbench.synthesis.sweep import design_point, load_spec

    for given, option in ((args.design, "DESIGN"), (args.overrides, "--set"), (names, "--coefficients"),
                          (args.scale, "--scale"), (args.decay, "--decay")):
        if given:
            raise InputError("with --sweep the design, its box and the question are the sweep's; give one or the "
                             "other", source=option, value=given if not isinstance(given, list) else " ".join(given))
    spec = load_spec(args.sweep) if Path(args.sweep).is_file() else None
    if spec is not None:
        if spec.outputs.get("gains", "nominal") != "nominal":
            raise InputError("the sweep retunes the gains for each draw (gains = \"retuned\"); the proof covers "
                             "the nominal vehicle's gains flown by every vehicle", source=args.sweep,
                             key="uncertainty.gains", value=spec.outputs.get("gains"))
        if not spec.bands:
            raise InputError("the sweep varies no coefficient (no band)", source=args.sweep, key="uncertainty")
        n_points = len(spec.design_points())
        if not 0 <= args.point < n_points:
            raise InputError(f"must be a design point of the sweep, 0 to {n_points - 1}", source="--point",
                             value=args.point)
    summary, _ = _run_sweep(args.sweep, option="--sweep", progress=not args.quiet and args.json_path != "-")
    spec = summary.spec
    d = design_point(spec.base, spec.design_points()[args.point])
    r = robust_interval(d, bands=dict(spec.bands), max_cells=args.max_cells)
    return r.with_sampled(summary, args.point)


def _parse_family(text: str) -> tuple[str, list[float]]:
    from workbench.linear.maps import FAMILY_PARAMETERS

    name, sep, vals = text.partition("=")
    name = name.strip()
    if not sep or name not in FAMILY_PARAMETERS:
        raise InputError(f"expected PARAM=V1,V2,... with PARAM one of {', '.join(FAMILY_PARAMETERS)}",
                         source="--family", value=text)
    try:
        values = [float(v) for v in vals.split(",") if v.strip()]
    except ValueError:
        raise InputError("values must be numbers separated by commas", source="--family",
                         value=text) from None
    if not 1 <= len(values) <= 8:
        raise InputError("give 1 to 8 values", source="--family", value=text)
    return name, values


def _cmd_map(args, design) -> dict:
    from workbench.bifurcation.maps import bifurcation_map, map_family
    from workbench.linear.maps import MapFamily

    family = _parse_family(args.family) if args.family else None
    flag = "--atlas" if getattr(args, "atlas", False) else "--folds"  # the name the user gave, in errors
    if getattr(args, "atlas", False):
        args.folds = True
    if args.folds_drag and not args.folds:
        raise InputError("goes with --folds", source="--folds-drag")
    if args.folds and design.gain_schedule is not None:
        raise InputError("fold curves are continued in (U/U0, T_C') for fixed gains at each T_C'; "
                         "this design is a gain schedule", source=flag)
    if family:
        fam = map_family(design, family[0], family[1], regions=bool(args.regions), strips=bool(args.figure))
        result, obj = fam, fam.to_dict()
    else:
        bmap = bifurcation_map(design, regions=bool(args.regions), codim2=True, strips=bool(args.figure))
        result, obj = bmap, bmap.to_dict(regions=bool(args.regions))
    folds = ()
    if args.folds:
        if family:
            raise InputError("goes with a single map, not with --family", source=flag)
        from workbench.bifurcation.atlas import fold_atlas
        from workbench.synthesis.executors import make_executor

        with _progress() as bar, make_executor() as ex:  # the scans and the curves on every core
            atlas = fold_atlas(design, result, progress=bar, executor=ex, drag=bool(args.folds_drag))
        folds = atlas.drawn
        obj["boundaries"] = obj["boundaries"] + [c.to_dict() for c in folds]
        obj["codim2"] = obj.get("codim2", []) + atlas.codim2_dicts()
        obj["atlas_scan"] = {"levels": list(atlas.scan_levels), "branches": [dict(r) for r in atlas.scanned],
                             "secondary": atlas.secondary_scan_dict(),
                             "secondary_cycles": [dict(r) for r in atlas.secondary_cycles]}
    loss = None
    if args.loss:
        if family:
            raise InputError("goes with a single map, not with --family", source="--loss")
        from workbench.timedomain.loss import dynamic_loss

        with _progress() as bar:
            loss = dynamic_loss(design, progress=bar)
        obj["dynamic_loss"] = loss.to_dict()
    extra = {} if family else {"loss": loss, "folds": folds}
    text = result.text() if family else MapFamily(parameter="", values=(), maps=(result,)).text()
    if folds:
        text += "\n" + atlas.text()
    _show(args, text, lambda: result.plot(**extra).figure)
    return obj


def _cmd_study(args, design) -> dict:
    from workbench.paper.studies import run_study

    st = run_study(design, args.study)

    _show(args, st.text(), lambda: st.plot().figure)
    return st.to_dict()
