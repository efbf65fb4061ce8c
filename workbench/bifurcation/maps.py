"""The bifurcation map with its nonlinear decorations (the paper's Figs 2-4).

:func:`~workbench.linear.maps.linear_map` finds and joins the crossings; here the Hopf
curves get their first Lyapunov coefficient at every point (the paper's Fig. 4:
super- or subcritical) and, on request, the codimension-2 points (GH, BT, ZH, HH) are
solved for on their defining systems.  So the linear room imports nothing nonlinear.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from workbench._checks import checked, flag, grid_or_flag, integer, is_design, optional, real_range, reals, text
from workbench.linear.eigen import _frozen
from workbench.linear.maps import FAMILY_PARAMETERS, BifurcationMap, Boundary, MapFamily, linear_map
from workbench.model.design import Design
from workbench.model.family import family_gains_at

__all__ = ["bifurcation_map", "map_family", "with_l1"]


def with_l1(bmap: BifurcationMap) -> BifurcationMap:
    """The map with the first Lyapunov coefficient l1 (1/(m s)) at every point of its
    Hopf curves (:func:`~workbench.bifurcation.normal_form.hopf_l1_batch`, all at once).

    Parameters
    ----------
    bmap : BifurcationMap
        A map whose Hopf boundaries may lack ``l1``.

    Returns
    -------
    BifurcationMap
        The same map, each Hopf boundary with ``l1`` filled in.
    """
    from workbench.bifurcation.normal_form import hopf_l1_batch

    design, bounds = bmap.design, bmap.boundaries
    hopf = [b for b in bounds if b.kind == "hopf"]
    if not hopf:
        return bmap
    T = np.concatenate([b.T_C for b in hopf])
    u = np.concatenate([b.u_ratio for b in hopf])
    # the gains of each point (a schedule's frozen at the point's speed: l1 is a property
    # of the vector field at the critical parameter)
    l1 = hopf_l1_batch(design, u * design.U0, family_gains_at(design, T, u), np.concatenate([b.omega for b in hopf]))
    out: list[Boundary] = []
    k = 0
    for b in bounds:
        if b.kind == "hopf":
            n = len(b.T_C)
            out.append(replace(b, l1=_frozen(l1[k:k + n])))
            k += n
        else:
            out.append(b)
    return replace(bmap, boundaries=tuple(out))


@checked(design=is_design, levels=optional(integer(2, 20000)), T_C_range=optional(real_range(0.01, 1.0e4, "T_C'")),
         u_ratio_range=optional(real_range(1e-6, 10.0, 'U/U0')), regions=grid_or_flag, l1=flag, codim2=flag,
         strips=flag, strip_halvings=integer(0, 60))
def bifurcation_map(design: Design, *, levels: int | None = None,
                    T_C_range: tuple[float, float] | None = None,
                    u_ratio_range: tuple[float, float] | None = None,
                    regions: bool | tuple[int, int] = False, l1: bool = True,
                    codim2: bool = False, strips: bool = False, strip_halvings: int = 24) -> BifurcationMap:
    """The two-parameter bifurcation map of a design (T_C' against U/U0).

    Parameters
    ----------
    design : Design
        The design; its gain family gives the rows (:func:`~workbench.model.control_law.family_gains`).
    levels : int, optional
        Number of T_C' levels (default: the design's, 400).
    T_C_range, u_ratio_range : (float, float), optional
        Map window in T_C' (dimensionless) and U/U0 (default: the design's).
    regions : bool or (n_T, n_u)
        Also classify regions on a grid (default shape ``constants.REGION_GRID``, (200, 320)).
    l1 : bool
        Compute the first Lyapunov coefficient at every Hopf point (the paper's Fig. 4).
    codim2 : bool
        Also solve for the codimension-2 points: generalized Hopf on the Hopf curves
        (needs ``l1``), Bogdanov-Takens, zero-Hopf and double Hopf (about 0.2 s); off by
        default so that the tuner's redraws and the studies do not pay for it.
    strips : bool
        Also classify the regions as strips with exact edges in U/U0 on the map's
        levels (:func:`~workbench.linear.maps.region_strips`; what the figures shade).
    strip_halvings : int
        Bisections of each strip edge that is not a crossing.

    Returns
    -------
    BifurcationMap
        Boundaries, and the regions, strips and codimension-2 points asked for.
    """
    result = linear_map(design, levels=levels, T_C_range=T_C_range, u_ratio_range=u_ratio_range,
                        regions=regions, strips=strips, strip_halvings=strip_halvings)
    if l1:
        result = with_l1(result)
    if l1 and codim2:  # each point solved for on its defining system, then confirmed
        from workbench.bifurcation.codim2 import codim2_points

        result = replace(result, codim2=codim2_points(design, result))
    return result


@checked(design=is_design, parameter=text, values=reals(min_len=1, max_len=200))
def map_family(design: Design, parameter: str, values, **kwargs) -> MapFamily:
    """Maps of one design with one parameter varied (the paper's Figs 7-9).

    Parameters
    ----------
    design : Design
        The design every member starts from.
    parameter : str
        One of ``FAMILY_PARAMETERS`` (U0 m/s, z_GB m, alpha, plane_scale, C_D, delta_sat rad,
        and the servo's ``actuator.time_constant`` s and ``actuator.rate_limit_deg_s`` deg/s;
        a rate limit moves no linear boundary, so its members' linear maps are equal).
    values : sequence of float
        The parameter's values, one map each, in the parameter's unit.
    **kwargs
        Passed to :func:`bifurcation_map`.

    Returns
    -------
    MapFamily
        The members' maps in the order of ``values``.
    """
    from workbench.errors import InputError

    if parameter not in FAMILY_PARAMETERS:
        raise InputError(f"cannot vary this parameter; allowed: {', '.join(FAMILY_PARAMETERS)}",
                         source="--family", key=parameter)
    def member(v):
        try:
            if parameter.startswith("actuator."):  # a key of the [actuator] table
                table = {**design.actuator.table(), parameter.split(".", 1)[1]: v}
                return design.with_(actuator=table)
            return design.with_(**{parameter: v})
        except InputError as exc:  # the value came from the family
            if exc.source == "Design.with_":
                raise InputError(exc.reason, source="--family", key=exc.key, value=exc.value) from None
            raise

    maps = tuple(bifurcation_map(member(v), **kwargs) for v in values)
    return MapFamily(parameter=parameter, values=tuple(values), maps=maps)
