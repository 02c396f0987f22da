"""The paper's claims, each checked with a number: the judging half of `scripts/reproduce`.

Pure functions of the results, so that `scripts/tests/test_reproduce.py` can feed them
curves and ensembles whose verdicts are known. Every claim is a tuple
(figure, the paper's claim, what we measure, verdict); verdicts are "agrees", "disagrees",
"not shown" (the number does not settle it) or "not run far enough".

Cell scenes (Figs 10-16) are ensembles: numbers are means ± standard errors over
seeds, comparisons are judged by z, the difference in combined standard errors, against
Z_SIGNIFICANT. Stretching curves (Figs 6-9) are deterministic single runs: comparisons are
judged by relative differences against CURVES_SAME. The thresholds are fixed here, before any
result is read, and printed with each number.
"""

import math
import statistics

#: A comparison of ensemble means is significant at |z| >= Z_SIGNIFICANT.
Z_SIGNIFICANT = 2.0
#: "The diagonal count decreases rapidly": it ends below DIAGONAL_RATIO of its start, and ...
DIAGONAL_RATIO = 0.5
#: ... its ensemble mean is halfway from the start to the end within the first RAPID of the
#: run's time.
RAPID = 0.1
#: "No clear preference": vertical and horizontal within SAME_SHARE of their sum.
SAME_SHARE = 0.1
#: "Much closer": the mean |vertical − horizontal| off the clamped edges below MUCH_CLOSER of
#: that over all cells.
MUCH_CLOSER = 0.5
#: "Comparable" ensemble means: within COMPARABLE of the larger.
COMPARABLE = 0.2
#: "Negligible" diagonal orientations: below NEGLIGIBLE of the cells on average.
NEGLIGIBLE = 0.1
#: Two stress-strain curves "overlap" (or "follow the same behaviour") where their stresses are
#: within CURVES_SAME of each other, relatively; a hydrogel "deviates" from the elastic sheet
#: beyond it.
CURVES_SAME = 0.05
#: "Lower k, lower stress": each curve of the ordered list at least ORDER_STEP above the one
#: before (relatively); a step below −ORDER_STEP is the other order. Smaller steps are within
#: what a change of mesh moves a curve by, and settle nothing.
ORDER_STEP = 0.01
#: Strains at which curves are read: small (the linear regime of Fig. 6), middle (the secant
#: of Fig. 6 against the small one), large (Gent's deviation, Fig. 8 bottom), and the grid of the
#: overlap checks. Orderings of hydrogels (Fig. 8) are read at the largest grid strain every
#: compared curve reaches, where the paper's curves separate most.
EPS_SMALL = 0.1
EPS_MID = 0.5
EPS_LARGE = 0.9
EPS_GRID = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)
#: Fig. 9 is read from the field snapshot nearest EPS_FIELD (the paper shows ε = 0.94), if one
#: lies within FIELD_TOL; "at the corners" (Fig. 7) means within CORNER of one.
EPS_FIELD = 0.9
FIELD_TOL = 0.1
CORNER = 0.1
#: Fig. 7's row "near the stress singularity" (the paper's ε = 0.95) is read from both sheets'
#: snapshots nearest EPS_LOCK, within 0.05: the last strain both elastic plane-stress curves
#: have a snapshot at (every 100 steps), so that the two are compared at one strain.
EPS_LOCK = 0.9


# ---- ensembles (cell scenes) --------------------------------------------------------------

def mean_se(x):
    """(mean, standard error) of a sample; the error is NaN for one value."""
    if len(x) < 2:
        return statistics.mean(x), float("nan")
    return statistics.mean(x), statistics.stdev(x) / math.sqrt(len(x))


def z_of(a, b):
    """(difference, z) of two (mean, se); z is NaN where an error is not defined (one seed)."""
    d = a[0] - b[0]
    s = math.sqrt(a[1] ** 2 + b[1] ** 2)
    if math.isnan(s):
        return d, math.nan
    return d, (d / s if s > 0 else (math.inf if d > 0 else -math.inf if d < 0 else 0.0))


def stat(row, col):
    """(mean, se) of a column of an ensemble row; se NaN where ensemble.csv leaves it empty
    (one seed at that step)."""
    se = row[f"{col}_se"]
    return row[f"{col}_mean"], math.nan if se is None else se


def at_time(rows, t):
    """The row whose t_mean is nearest to t."""
    return min(rows, key=lambda r: abs(r["t_mean"] - t))


def apart(*values):
    """How far apart non-negative values (counts) are: (largest − smallest) / largest; 0 when
    all are 0."""
    top = max(values)
    return (top - min(values)) / top if top > 0 else 0.0


def fmt(ms, digits=1):
    m, se = ms
    if se is None or (isinstance(se, float) and math.isnan(se)):
        return f"{m:.{digits}f}"
    return f"{m:.{digits}f} ± {se:.{digits}f}"


def verdict_cmp(z, expect_positive=True):
    if math.isnan(z):
        return "not judged: one seed"
    if abs(z) < Z_SIGNIFICANT:
        return "not shown"
    return "agrees" if (z > 0) == expect_positive else "disagrees"


def cell_claims(ens, edge_shares, chains=None, splits=None):
    """Claims of Figs 10, 13, 14, 16 from finished ensembles.

    ens: scene -> ensemble.csv rows (dicts of floats, by step); edge_shares: scene ->
    (mean, se) of the share of cells on the clamped edges at the last step; chains: scene ->
    {1: (mean, se), 2: (mean, se)} of the cell-weighted chain length of vertical (1) and
    horizontal (2) cells at the last step; splits: scene -> per seed ((vertical, horizontal)
    of all cells, (vertical, horizontal) of the cells off the clamped edges) at the last step.
    """
    chains = chains or {}
    splits = splits or {}
    claims = []
    # a standard error needs two seeds at the last step (more failed): such a scene is not judged
    few = {s for s, rows in ens.items() if (rows[-1].get("n") or 0) < 2}
    for s in sorted(few):
        claims.append(("10–16", f"{s}: the claims on this scene",
                       f"{int(ens[s][-1].get('n') or 0)} seed(s) reached its last step, "
                       f"t = {ens[s][-1]['t_mean']:.3g}", "not judged: fewer than 2 seeds"))
    ens = {s: rows for s, rows in ens.items() if s not in few}

    def final(s):
        return ens[s][-1]

    t_end = {s: final(s)["t_mean"] for s in ens}
    for s in ("elastic_nh_plane_stress", "elastic_nh_plane_strain"):
        if s in ens:
            d0, d1 = stat(ens[s][0], "diagonal"), stat(final(s), "diagonal")
            ratio = d1[0] / d0[0] if d0[0] else float("nan")
            half = next(r["t_mean"] for r in ens[s]
                        if r["diagonal_mean"] <= (d0[0] + d1[0]) / 2)
            claims.append(("13", f"{s}: the number of diagonal cells decreases rapidly",
                           f"diagonal {fmt(d0)} at t = 0, {fmt(d1)} at t = {t_end[s]:.3g}, "
                           f"{ratio:.2f} of the start, halfway there by t = {half:.3g}; agrees "
                           f"below {DIAGONAL_RATIO} of the start, halfway within the first "
                           f"{RAPID:.0%} of the run",
                           "agrees" if ratio < DIAGONAL_RATIO and half <= RAPID * t_end[s]
                           else "disagrees"))
    s, s2 = "elastic_nh_plane_stress", "elastic_nh_plane_strain"
    if s in ens:
        d, z = z_of(stat(final(s), "vertical"), stat(final(s), "horizontal"))
        claims.append(("13 left", "plane stress: cells favour a vertical orientation",
                       f"vertical − horizontal = {d:.1f} (z = {z:.1f}) at t = {t_end[s]:.3g}",
                       verdict_cmp(z)))
    if s in ens and chains.get(s):
        v, h = chains[s][1], chains[s][2]
        d, z = z_of(v, h)
        claims.append(("14 left", "plane stress: the cells form long-range alignments in the "
                       "vertical direction", f"length of the chain a cell sits in, vertical "
                       f"{fmt(v, 2)} against horizontal {fmt(h, 2)} (z = {z:.1f}) at "
                       f"t = {t_end[s]:.3g}", verdict_cmp(z)))
    if s2 in ens:
        v, h = stat(final(s2), "vertical"), stat(final(s2), "horizontal")
        d, z = z_of(v, h)
        share = abs(d) / (v[0] + h[0])
        claims.append(("13 right", "plane strain: no clear preference for one orientation",
                       f"vertical − horizontal = {d:.1f} (z = {z:.1f}), {share:.0%} of "
                       f"vertical + horizontal; agrees within {SAME_SHARE:.0%} of it",
                       "agrees" if share < SAME_SHARE else "disagrees"))
    if s in ens and s2 in ens:
        d, z = z_of(stat(final(s), "vertical"), stat(final(s2), "vertical"))
        claims.append(("13", "more vertical cells in plane stress than in plane strain",
                       f"vertical count, stress − strain = {d:.1f} (z = {z:.1f})", verdict_cmp(z)))
        a_, b_ = stat(final(s), "n_dipole"), stat(final(s2), "n_dipole")
        r = apart(a_[0], b_[0])
        claims.append(("13", "the effective dipole count is comparable in both",
                       f"N_dipole {fmt(a_)} (stress) and {fmt(b_)} (strain), {100 * r:.0f} % "
                       f"apart; agrees within {COMPARABLE:.0%}",
                       "agrees" if r < COMPARABLE else "disagrees"))
        claims += _more_on_edges(edge_shares, (s2, "strain"), (s, "stress"), "14",
                                 "plane strain covers the clamped edges with more cells than "
                                 "plane stress")
        d, z = z_of(stat(final(s2), "horizontal"), stat(final(s), "horizontal"))
        claims.append(("14", "plane strain cells acquire a more horizontal orientation than "
                       "plane stress ones", f"horizontal count, strain − stress = {d:.1f} "
                       f"(z = {z:.1f}) at t = {t_end[s]:.3g}", verdict_cmp(z)))
        if chains.get(s) and chains.get(s2):
            a_, b_ = chains[s][1], chains[s2][1]
            d, z = z_of(a_, b_)
            claims.append(("14", "the vertical alignments are shorter in plane strain than in "
                           "plane stress", f"length of the vertical chain a vertical cell sits "
                           f"in: {fmt(a_, 2)} (stress), {fmt(b_, 2)} (strain), z = {z:.1f}",
                           verdict_cmp(z)))
    claims += _without_edges(splits, s, s2, ens)
    claims += stretched_claims(ens, edge_shares, t_end)
    for s in ("hydrogel_nh_ac", "hydrogel_gent_ac", "hydrogel_gent_ch"):
        if s in ens:
            d, z = z_of(stat(final(s), "vertical"), stat(final(s), "horizontal"))
            claims.append(("16", f"{s}: behaves like the elastic plane-stress sheet "
                           "(vertical favoured)",
                           f"vertical − horizontal = {d:.1f} (z = {z:.1f}) at t = {t_end[s]:.3g}",
                           verdict_cmp(z)))
    hyd = [h for h in ("hydrogel_nh_ac", "hydrogel_gent_ac", "hydrogel_gent_ch") if h in ens]
    if len(hyd) == 3:
        for col in ("vertical", "horizontal"):
            vals = {h: stat(final(h), col)[0] for h in hyd}
            spread = apart(*vals.values())
            claims.append(("16", f"under plane stress the three hydrogels behave quite "
                           f"similarly ({col} count)", ", ".join(f"{h} {v:.1f}" for h, v in
                                                               vals.items())
                           + f": {100 * spread:.0f} % apart; agrees within {COMPARABLE:.0%}",
                           "agrees" if spread < COMPARABLE else "disagrees"))
    h, e = "hydrogel_gent_ch", "elastic_nh_plane_stress"
    if h in ens and e in ens:
        for col in ("vertical", "horizontal"):
            a_, b_ = stat(final(h), col)[0], stat(final(e), col)[0]
            r = apart(a_, b_)
            claims.append(("15, 16 right", f"Gent Cahn–Hilliard hydrogel comparable to the "
                           f"elastic sheet ({col} count)", f"{a_:.1f} against {b_:.1f}, "
                           f"{100 * r:.0f} % apart; agrees within {COMPARABLE:.0%}",
                           "agrees" if r < COMPARABLE else "disagrees"))
    return claims


def stretched_claims(ens, edge_shares, t_end):
    """Fig. 10, 11, 12: cells on the stretched Allen–Cahn hydrogels."""
    claims = []
    nh, g = "stretched_nh_ac", "stretched_gent_ac"
    for s in (nh, g):
        if s not in ens:
            continue
        if t_end[s] < 0.1:
            claims.append(("10", f"{s}: flip from vertical to horizontal between t = 0.05 and 0.1",
                           f"runs end at t = {t_end[s]:.3g}", "not run far enough"))
            continue
        r05, r10 = at_time(ens[s], 0.05), at_time(ens[s], 0.1)
        d05, z05 = z_of(stat(r05, "vertical"), stat(r05, "horizontal"))
        d10, z10 = z_of(stat(r10, "horizontal"), stat(r10, "vertical"))
        ok = z05 >= Z_SIGNIFICANT and z10 >= Z_SIGNIFICANT
        bad = z05 <= -Z_SIGNIFICANT or z10 <= -Z_SIGNIFICANT
        claims.append(("10", f"{s}: mainly vertical at t = 0.05, mainly horizontal at t = 0.1",
                       f"vertical − horizontal at t = {r05['t_mean']:.3g}: {d05:.1f} (z = {z05:.1f}); "
                       f"horizontal − vertical at t = {r10['t_mean']:.3g}: {d10:.1f} (z = {z10:.1f})",
                       "agrees" if ok else ("disagrees" if bad else "not shown")))
        late = [r for r in ens[s] if r["t_mean"] >= 0.1]
        cells = sum(stat(ens[s][-1], c)[0] for c in ("vertical", "horizontal", "diagonal"))
        share = sum(stat(r, "diagonal")[0] for r in late) / len(late) / cells
        claims.append(("10", f"{s}: diagonal orientations negligible for most of the time",
                       f"diagonal share of the cells, mean over {late[0]['t_mean']:.2g} ≤ t ≤ "
                       f"{t_end[s]:.3g}: {share:.3f}; agrees below {NEGLIGIBLE}",
                       "agrees" if share < NEGLIGIBLE else "disagrees"))
        if t_end[s] < 3.0:
            continue
        r1, r3 = at_time(ens[s], 1.0), at_time(ens[s], 3.0)
        dh, zh = z_of(stat(r3, "horizontal"), stat(r1, "horizontal"))
        dn, zn = z_of(stat(r3, "n_dipole"), stat(r1, "n_dipole"))
        if s == nh:
            flat = abs(zh) < Z_SIGNIFICANT or abs(dh) < 0.05 * stat(r1, "horizontal")[0]
            claims.append(("10 left", "NH: horizontal count basically constant for 1 < t < 3",
                           f"horizontal(3) − horizontal(1) = {dh:.1f} (z = {zh:.1f}); agrees "
                           "if |z| < 2 or within 5 % of horizontal(1)",
                           "agrees" if flat else "disagrees"))
            claims.append(("10 left", "NH: chains keep growing (N_dipole falls) for 1 < t < 3",
                           f"N_dipole(3) − N_dipole(1) = {dn:.1f} (z = {zn:.1f})",
                           verdict_cmp(-zn)))
        else:
            claims.append(("10 right", "Gent: horizontal cells decrease for 1 < t < 3",
                           f"horizontal(3) − horizontal(1) = {dh:.1f} (z = {zh:.1f})",
                           verdict_cmp(-zh)))
            r05 = at_time(ens[s], 0.5)
            d, z = z_of(stat(r1, "n_dipole"), stat(r05, "n_dipole"))
            claims.append(("10 right", "Gent: chains shorten (N_dipole rises) during "
                           "0.5 < t < 1", f"N_dipole(1) − N_dipole(0.5) = {d:.1f} (z = {z:.1f})",
                           verdict_cmp(z)))
    if nh in ens and g in ens and min(t_end[nh], t_end[g]) >= 0.1:
        rows = {t: (at_time(ens[g], t), at_time(ens[nh], t)) for t in (0.05, 0.1)}  # Gent, NH
        zs = []  # (t, column, Gent mean, neo-Hooke mean, z)
        for t, (rg, rn) in rows.items():
            for col in ("vertical", "horizontal"):
                a, b = stat(rg, col), stat(rn, col)
                zs.append((t, col, a[0], b[0], z_of(a, b)[1]))
        t_w, col_w, g_w, nh_w, z_w = max(zs, key=lambda x: abs(x[4]))
        flips = [flip_time(ens[x]) for x in (nh, g)]
        # the paper's reason for the claim is "the same linear material behavior": the sheets'
        # stress at the same strain says whether the two hydrogels have it
        sg, sn = (stat(r, "stress")[0] for r in rows[0.1])
        rel_s = f"{100 * rel(sg, sn):+.0f} %" if sn != 0 else "no relative figure: neo-Hooke 0"
        claims.append(("10", "neo-Hooke and Gent hydrogels evolve the same for t < 0.1",
                       f"Gent − neo-Hooke, vertical and horizontal at t = 0.05 and 0.1: largest "
                       f"|z| = {abs(z_w):.1f} ({col_w} at t = {t_w}: Gent {g_w:.1f}, neo-Hooke "
                       f"{nh_w:.1f}); agrees if every |z| < {Z_SIGNIFICANT:g}. The mean "
                       "horizontal count first exceeds the vertical one at t = "
                       + ", ".join("–" if f is None else f"{f:.3g}" for f in flips)
                       + f" (neo-Hooke, Gent). The sheet's σ_eng at t = 0.1: Gent {sg:.3g}, "
                       f"neo-Hooke {sn:.3g} ({rel_s})",
                       "agrees" if abs(z_w) < Z_SIGNIFICANT else "disagrees"))
        claims += _more_on_edges(edge_shares, (g, "Gent"), (nh, "neo-Hooke"), "11 e, 12 e",
                                 "cells gather at the clamped top and bottom edges faster on "
                                 "the Gent hydrogel than on the neo-Hookean one")
    return claims


def flip_time(rows):
    """The first t > 0 at which horizontal cells outnumber vertical ones (means over seeds),
    or None."""
    return next((r["t_mean"] for r in rows
                 if r["t_mean"] > 0 and r["horizontal_mean"] > r["vertical_mean"]), None)


def _without_edges(splits, stress, strain, ens):
    """The text beside Figs 13 and 14: with the cells on the clamped edges left out, vertical
    − horizontal grows in plane stress, and in plane strain the two come much closer, the cells
    off the edges "almost uniformly oriented vertically and horizontally". Per seed, from the
    final cells (splits, see cell_claims); judged by z of the paired per-seed differences."""
    claims = []
    if stress in ens and splits.get(stress) and len(splits[stress]) >= 2:
        grow = [(vo - ho) - (v - h) for (v, h), (vo, ho) in splits[stress]]
        m, se = mean_se(grow)
        _, z = z_of((m, se), (0.0, 0.0))
        claims.append(("13, 14 left", "plane stress: leaving out the cells on the clamped edges, "
                       "the difference between vertical and horizontal cells increases",
                       f"(vertical − horizontal) off the edges minus over all cells: "
                       f"{fmt((m, se))} per seed (z = {z:.1f})", verdict_cmp(z)))
    if strain in ens and splits.get(strain) and len(splits[strain]) >= 2:
        sp = splits[strain]
        closer = [abs(v - h) - abs(vo - ho) for (v, h), (vo, ho) in sp]
        m, se = mean_se(closer)
        _, z = z_of((m, se), (0.0, 0.0))
        all_, off = (statistics.mean(abs(v - h) for (v, h), _ in sp),
                     statistics.mean(abs(vo - ho) for _, (vo, ho) in sp))
        ratio = off / all_ if all_ else math.nan
        ok = z >= Z_SIGNIFICANT and ratio < MUCH_CLOSER
        claims.append(("13, 14 right", "plane strain: leaving out the cells on the clamped edges, "
                       "the numbers of vertical and horizontal cells become much closer",
                       f"mean |vertical − horizontal|: {all_:.1f} over all cells, {off:.1f} off "
                       f"the edges ({ratio:.2f} of it; much closer below {MUCH_CLOSER}); the "
                       f"paired difference {fmt((m, se))} (z = {z:.1f})",
                       "agrees" if ok else ("disagrees" if z <= -Z_SIGNIFICANT or ratio >= 1
                                            else "not shown")))
        share = [abs(vo - ho) / (vo + ho) for _, (vo, ho) in sp if vo + ho]
        ms = mean_se(share)
        claims.append(("14 right", "plane strain: the cells away from the clamped edges are "
                       "almost uniformly oriented vertically and horizontally",
                       f"|vertical − horizontal| / (vertical + horizontal) off the edges: "
                       f"{fmt(ms, 3)}; agrees below {SAME_SHARE}",
                       "agrees" if ms[0] < SAME_SHARE else "disagrees"))
    return claims


def _more_on_edges(edge_shares, more, fewer, fig, what):
    """The share of cells on the clamped edges at the end is larger in scene `more` than in
    `fewer` (each a (scene, label)); [] when either share is missing."""
    a, b = edge_shares.get(more[0]), edge_shares.get(fewer[0])
    if not (a and b):
        return []
    d, z = z_of(a, b)
    return [(fig, what, f"share of cells on y = 0 or 1 at the end: {more[1]} {fmt(a, 3)}, "
             f"{fewer[1]} {fmt(b, 3)} (z = {z:.1f})", verdict_cmp(z))]


# ---- stretching curves (no cells) ---------------------------------------------------------

def stress_at(curve, eps):
    """σ_eng at strain eps, linear between the curve's rows; None beyond its last row.

    curve: [(strain, stress)] in step order (strain non-decreasing; repeated strains, as at
    the start, keep their last stress)."""
    prev = None
    for e, s in curve:
        if e >= eps:
            if prev is None or e == prev[0]:
                return s
            w = (eps - prev[0]) / (e - prev[0])
            return prev[1] + w * (s - prev[1])
        prev = (e, s)
    return None


def rel(a, b):
    """(a − b)/|b|."""
    return (a - b) / abs(b)


def _need(curves, names, eps):
    """The stresses of the named curves at eps, or the reason they cannot be read there."""
    missing = [n for n in names if n not in curves]
    if missing:
        return None, ("not run", f"no ended run of {', '.join(missing)}")
    vals = {n: stress_at(curves[n], eps) for n in names}
    short = [n for n, v in vals.items() if v is None]
    if short:
        ends = ", ".join(f"{n} ends at ε = {curves[n][-1][0]:.3g}" for n in short)
        return None, ("not run far enough", ends)
    return vals, None


def _stiffening(curves, name, stiffen, fig, what):
    """Secant stiffness σ/ε at EPS_MID against EPS_SMALL: > 1 + CURVES_SAME stiffens, below
    1 − CURVES_SAME softens."""
    lo, why = _need(curves, [name], EPS_SMALL)
    hi, why2 = _need(curves, [name], EPS_MID)
    if why or why2:
        v, m = why or why2
        return (fig, what, m, v)
    r = (hi[name] / EPS_MID) / (lo[name] / EPS_SMALL)
    if stiffen:
        verdict = "agrees" if r > 1 + CURVES_SAME else ("disagrees" if r < 1 else "not shown")
    else:
        verdict = "agrees" if r < 1 - CURVES_SAME else ("disagrees" if r > 1 else "not shown")
    return (fig, what, f"secant σ/ε at ε = {EPS_MID} over that at ε = {EPS_SMALL}: {r:.3f}",
            verdict)


def common_strain(curves, names):
    """The largest strain of EPS_GRID that every named curve reaches (None if none does)."""
    if any(n not in curves for n in names):
        return None
    reach = [e for e in EPS_GRID if all(stress_at(curves[n], e) is not None for n in names)]
    return reach[-1] if reach else None


def _ordered(curves, names, eps, fig, what):
    """σ(names[0]) < σ(names[1]) < ... at eps (None: at common_strain), each step beyond
    ORDER_STEP."""
    eps = eps if eps is not None else (common_strain(curves, names) or EPS_GRID[0])
    vals, why = _need(curves, names, eps)
    if why:
        return (fig, what, why[1], why[0])
    steps = [rel(vals[b], vals[a]) for a, b in zip(names, names[1:])]
    shown = " < ".join(f"{vals[n]:.4g}" for n in names)
    verdict = ("agrees" if all(s > ORDER_STEP for s in steps)
               else "disagrees" if any(s < -ORDER_STEP for s in steps) else "not shown")
    return (fig, what, f"σ_eng at ε = {eps}: {shown} (steps of "
            + ", ".join(f"{100 * s:+.1f} %" for s in steps) + f"; each must exceed "
            f"{ORDER_STEP:.0%})", verdict)


def _close(curves, a, b, grid, fig, what):
    """max |σ_a − σ_b|/σ_b over the strains of grid both curves reach, against CURVES_SAME."""
    if a not in curves or b not in curves:
        return (fig, what, f"no ended run of {a if a not in curves else b}", "not run")
    both = [(e, stress_at(curves[a], e), stress_at(curves[b], e)) for e in grid]
    both = [(e, sa, sb) for e, sa, sb in both if sa is not None and sb is not None]
    if not both:
        return (fig, what, "no common strain", "not run far enough")
    pts = [e for e, _, _ in both]
    d, e = max((abs(rel(sa, sb)), e) for e, sa, sb in both)
    return (fig, what, f"largest relative difference {100 * d:.2f} % (at ε = {e:g}; "
            f"ε = {pts[0]:g}–{pts[-1]:g} compared; agrees within {CURVES_SAME:.0%})",
            "agrees" if d < CURVES_SAME else "disagrees")


def _closer(curves, names, ref, eps, fig, what):
    """|σ − σ_ref| grows along names at eps (None: at common_strain; names[0] closest)."""
    eps = eps if eps is not None else (common_strain(curves, names + [ref]) or EPS_GRID[0])
    vals, why = _need(curves, names + [ref], eps)
    if why:
        return (fig, what, why[1], why[0])
    devs = [abs(rel(vals[n], vals[ref])) for n in names]
    shown = " < ".join(f"{100 * d:.1f} %" for d in devs)
    ok = all(a < b for a, b in zip(devs, devs[1:]))
    return (fig, what, f"|σ − σ_elastic|/σ_elastic at ε = {eps}: {shown}",
            "agrees" if ok else "disagrees")


def solvent_uptake(field):
    """∫(c − c̄) dX / |Ω| over the reference sheet, P1 on the vertex triangles of a field
    snapshot: dict with points [(x, y)], triangles [(a, b, c)], c [...], c_bar."""
    pts, c, cb = field["points"], field["c"], field["c_bar"]
    total = area = 0.0
    for a, b, d in field["triangles"]:
        (xa, ya), (xb, yb), (xd, yd) = pts[a], pts[b], pts[d]
        A = abs((xb - xa) * (yd - ya) - (xd - xa) * (yb - ya)) / 2
        total += A * ((c[a] + c[b] + c[d]) / 3 - cb)
        area += A
    return total / area


def band_mean(field, inside):
    vals = [ci for (x, y), ci in zip(field["points"], field["c"]) if inside(x, y)]
    return sum(vals) / len(vals)


def waist(field):
    """The deformed sheet's width at mid-height: 1 + u_x(1, 0.5) − u_x(0, 0.5), at the vertices
    nearest those points."""
    def ux(p):
        k = min(range(len(field["points"])), key=lambda i: math.dist(field["points"][i], p))
        return field["u"][k][0]
    return 1 + ux((1.0, 0.5)) - ux((0.0, 0.5))


def _nearest(f, x, y):
    """The index of the point of field f nearest (x, y)."""
    return min(range(len(f["points"])),
               key=lambda i: (f["points"][i][0] - x) ** 2 + (f["points"][i][1] - y) ** 2)


def _largest(f):
    """(value, its point, the point's distance to the nearest corner) of the largest
    tr(C − I) of field f."""
    k = max(range(len(f["trC"])), key=lambda i: f["trC"][i])
    x, y = f["points"][k]
    return f["trC"][k], (x, y), min(math.hypot(x - a, y - b) for a in (0, 1) for b in (0, 1))


def _fig7_larger_strains(field_at, gent, nh):
    """Fig. 7's rows at ε = 0.7 and near 0.95 (read at EPS_LOCK): the neo-Hookean sheet
    deforms more, in the middle and at the corners; near the lock the Gent sheet's tr(C − I)
    approaches J_m while the neo-Hookean corner grows further. "More" is judged as an ordering,
    by ORDER_STEP. Vertex values are averages of the elements' corner values, where the P2 field
    is extrapolated past the quadrature points at which the solver keeps tr(C − I) < J_m, so a
    Gent vertex may show a little more than J_m: "close" is within CURVES_SAME either side."""
    c = []
    what = ("elastic plane stress, ε = 0.7: the neo-Hookean sheet deforms more than the Gent "
            "one (larger tr(C − I)), both in the corner and in the centre")
    fg, fn = field_at(gent, 0.7, 0.05), field_at(nh, 0.7, 0.05)
    if not (fg and fn and fg.get("trC") and fn.get("trC")):
        c.append(("7", what, "no fields of both near ε = 0.7", "not run"))
    else:
        cg, cn = fg["trC"][_nearest(fg, 0.5, 0.5)], fn["trC"][_nearest(fn, 0.5, 0.5)]
        (mg, _, _), (mn, _, _) = _largest(fg), _largest(fn)
        ok = rel(cn, cg) > ORDER_STEP and rel(mn, mg) > ORDER_STEP
        c.append(("7", what, f"tr(C − I) at the centre: neo-Hooke {cn:.4g}, Gent {cg:.4g} "
                  f"({100 * rel(cn, cg):+.1f} %); largest: {mn:.4g} against {mg:.4g} "
                  f"({100 * rel(mn, mg):+.1f} %) at ε = {fn['strain']:.3g}; each must exceed "
                  f"{ORDER_STEP:.0%}", "agrees" if ok else "disagrees"))
    what = ("elastic plane stress, near the stress singularity (ε = 0.95): the Gent sheet's "
            "tr(C − I) comes close to J_m, while the neo-Hookean sheet develops larger "
            "deformation gradients in the corner")
    fg, fn = field_at(gent, EPS_LOCK, 0.05), field_at(nh, EPS_LOCK, 0.05)
    if not (fg and fn and fg.get("trC") and fn.get("trC") and fg.get("jm")):
        c.append(("7", what, f"no fields of both near ε = {EPS_LOCK}", "not run"))
    else:
        (mg, _, _), (mn, _, dn) = _largest(fg), _largest(fn)
        ok = abs(mg / fg["jm"] - 1) <= CURVES_SAME and rel(mn, mg) > ORDER_STEP and dn <= CORNER
        c.append(("7", what, f"largest tr(C − I) (at the vertices) at ε = {fg['strain']:.3g}: "
                  f"Gent {mg:.4g} = {mg / fg['jm']:.3f} J_m (close: within {CURVES_SAME:.0%}), "
                  f"neo-Hooke {mn:.4g}, {dn:.3f} from a corner (more: by {ORDER_STEP:.0%}); "
                  "ε = 0.9 is the last strain both curves have a snapshot at",
                  "agrees" if ok else "disagrees"))
    return c


#: The Allen–Cahn C₀ = 1 stretching scenes (neo-Hooke, Gent) of Figs 8 bottom and 9.
AC_C1 = ("stretch_nh_plane_stress_ac_c1", "stretch_gent_plane_stress_ac_c1")


def curve_claims(curves):
    """The claims of Figs 6 and 8, read from the stress-strain curves alone (scene ->
    [(strain, stress)]), in a fixed order."""
    c = []
    g_ps, g_pe = "stretch_gent_plane_stress_elastic", "stretch_gent_plane_strain_elastic"
    n_ps, n_pe = "stretch_nh_plane_stress_elastic", "stretch_nh_plane_strain_elastic"
    # Fig. 6
    for name, kin in ((g_ps, "plane stress"), (g_pe, "plane strain")):
        c.append(_stiffening(curves, name, True, "6", f"elastic Gent, {kin}: the stress grows "
                             "super-linearly (strain-stiffening)"))
    for name, kin in ((n_ps, "plane stress"), (n_pe, "plane strain")):
        c.append(_stiffening(curves, name, False, "6", f"elastic neo-Hooke, {kin}: the stress "
                             "grows sub-linearly (strain-softening)"))
    for g, n, kin in ((g_ps, n_ps, "plane stress"), (g_pe, n_pe, "plane strain")):
        c.append(_close(curves, g, n, (0.05, EPS_SMALL), "6", f"{kin}: Gent and neo-Hooke "
                        f"follow the same behaviour for small strains (ε ≤ {EPS_SMALL})"))
    for ps, pe, law in ((g_ps, g_pe, "Gent"), (n_ps, n_pe, "neo-Hooke")):
        c.append(_ordered(curves, [ps, pe], EPS_SMALL, "6", f"{law}: plane strain is stiffer "
                          "than plane stress at small strains"))
    # Fig. 8 top: conserved solvent
    for k in ("c0p01", "c1", "c100"):
        c.append(_close(curves, f"stretch_gent_plane_stress_ch_{k}", g_ps, EPS_GRID, "8 top",
                        f"plane stress, Gent Cahn–Hilliard C₀ = {k[1:].replace('p', '.')}: "
                        "the curve overlaps the elastic one"))
    c.append(_close(curves, "stretch_nh_plane_stress_ch_c1", n_ps, EPS_GRID, "8 top",
                    "plane stress, neo-Hooke Cahn–Hilliard C₀ = 1: overlaps the elastic curve "
                    "(\"similar for neo-Hookean hydrogels\")"))
    ch_pe = [f"stretch_gent_plane_strain_ch_{k}" for k in ("c0p01", "c1", "c100")]
    c.append(_ordered(curves, ch_pe, None, "8 top", "plane strain, Gent Cahn–Hilliard: "
                      "lower k, lower stress (C₀ = 0.01 < 1 < 100)"))
    c.append(_closer(curves, list(reversed(ch_pe)), g_pe, None, "8 top",
                     "plane strain, Gent Cahn–Hilliard: as k grows the curve converges to the "
                     "elastic one"))
    # Fig. 8 bottom: solvent exchange (Allen–Cahn), plane stress
    for law, el in (("gent", g_ps), ("nh", n_ps)):
        name = "Gent" if law == "gent" else "neo-Hooke"
        ac = [f"stretch_{law}_plane_stress_ac_{k}" for k in ("c0p01", "c1", "c100")]
        c.append(_ordered(curves, ac, None, "8 bottom", f"{name} Allen–Cahn: smaller k, "
                          "softer (C₀ = 0.01 < 1 < 100)"))
        c.append(_closer(curves, list(reversed(ac)), el, None, "8 bottom", f"{name} "
                         "Allen–Cahn: the larger k, the closer to the elastic sheet"))
    nh, gent = AC_C1
    v02, why = _need(curves, [nh, n_ps, gent, g_ps], 0.2)
    v09, why9 = _need(curves, [gent, g_ps], EPS_LARGE)
    what = ("Allen–Cahn C₀ = 1 against elastic: the neo-Hooke hydrogel deviates at all "
            "strains, the Gent one only at large strains")
    if why or why9:
        v, m = why or why9
        c.append(("8 bottom", what, m, v))
    else:
        dn, dg, dg9 = (abs(rel(v02[nh], v02[n_ps])), abs(rel(v02[gent], v02[g_ps])),
                       abs(rel(v09[gent], v09[g_ps])))
        ok = dn > CURVES_SAME and dg < CURVES_SAME and dg9 > CURVES_SAME
        # the whole profile, relative and absolute, so that a reader sees where Gent deviates
        prof = [(e, rel(stress_at(curves[gent], e), stress_at(curves[g_ps], e)),
                 stress_at(curves[gent], e) - stress_at(curves[g_ps], e))
                for e in EPS_GRID if stress_at(curves[gent], e) is not None
                and stress_at(curves[g_ps], e) is not None]
        text = (f"relative difference at ε = 0.2: neo-Hooke {100 * dn:.1f} %, Gent "
                f"{100 * dg:.1f} %; Gent at ε = {EPS_LARGE}: {100 * dg9:.1f} % (deviates beyond "
                f"{CURVES_SAME:.0%})")
        small = [abs(d) for e, _, d in prof if e <= 0.6]
        if small:
            text += (". Gent hydrogel − elastic at ε = " + ", ".join(f"{e:g}" for e, _, _ in prof)
                     + ": " + ", ".join(f"{100 * r:+.1f}" for _, r, _ in prof) + " % of σ, "
                     + ", ".join(f"{d:+.2g}" for _, _, d in prof) + " in σ_eng (largest "
                     f"|Δσ_eng| up to ε = 0.6: {max(small):.2g})")
        c.append(("8 bottom", what, text, "agrees" if ok else "disagrees"))
    return c


def with_published(ours, theirs):
    """Each claim of ours with, where the published code's curves hold every curve it reads
    as far as it reads them (their verdict is not "not run" or "not run far enough"), what they
    give: the same rule on the same scenes at
    the published τ = 0.01 (tests/data), so that a disagreement can be told apart from a
    difference between the two codes: where our verdict is not "agrees", a published verdict
    that is the same says the result is not a difference between the codes, and one that
    differs from ours (either way) says that it is one, of the codes or of their τ."""
    if theirs is None:
        return ours
    # paired by figure and claim text, which name a claim in both lists
    by_claim = {(fig, what): (pm, pv) for fig, what, pm, pv in theirs}
    if len(by_claim) != len(theirs):
        raise ValueError("two published claims have the same figure and text")
    out = []
    would = {"agrees": "would agree", "disagrees": "would disagree"}
    for fig, what, m, v in ours:
        pm, pv = by_claim.get((fig, what), (None, "not run"))
        if pv not in ("not run", "not run far enough"):
            said = would.get(pv, pv)
            if pv != v:
                said += ", unlike ours: a difference between the two codes or their τ"
            elif v != "agrees":
                said += ", as ours: not a difference between the two codes"
            m = f"{m}. The published code's curves (τ = 0.01, `tests/data`): {pm} ({said})"
        out.append((fig, what, m, v))
    return out


def stretch_claims(curves, field_at, published=None):
    """Claims of Figs 6-9 from the load-free stretching runs.

    curves: scene -> [(strain, stress)]; field_at(scene, eps, tol): the field snapshot of the
    scene nearest strain eps if within tol, else None; a
    dict with points, triangles, c, trC, u (see solvent_uptake and waist), "strain", "c_bar"
    and "jm" (J_m of a Gent scene, else None); published: scene -> [(strain, stress)] of the
    published code's curves (tests/data), whose reading of each curve claim is added to ours
    (`with_published`)."""
    c = with_published(curve_claims(curves),
                       curve_claims(published) if published is not None else None)
    g_ps, n_ps = "stretch_gent_plane_stress_elastic", "stretch_nh_plane_stress_elastic"
    nh, gent = AC_C1
    # Fig. 7: where the elastic sheets deform
    for s, who in ((g_ps, "Gent"), (n_ps, "neo-Hooke")):
        what = (f"elastic {who}, plane stress, ε = 0.2: the largest deformation gradients are "
                "at the corners")
        f = field_at(s, 0.2, 0.05)
        if f is None or f.get("trC") is None:
            c.append(("7", what, f"no field of {s} near ε = 0.2", "not run"))
            continue
        top, (x, y), dist = _largest(f)
        c.append(("7", what, f"max tr(C − I) = {top:.3f} at ({x:.3f}, {y:.3f}), "
                  f"{dist:.3f} from the nearest corner at ε = {f['strain']:.3g}; agrees within "
                  f"{CORNER}", "agrees" if dist <= CORNER else "disagrees"))
    c += _fig7_larger_strains(field_at, g_ps, n_ps)
    # Fig. 9: where the solvent goes, at ε ≈ EPS_FIELD
    for s, absorbs, who in ((nh, True, "neo-Hooke absorbs solvent (volume grows)"),
                            (gent, False, "Gent releases solvent (volume shrinks)")):
        what = f"Allen–Cahn, k = 0.5 (C₀ = 1), stretched: {who}"
        f = field_at(s, EPS_FIELD, FIELD_TOL)
        if f is None or f.get("c") is None:
            c.append(("9 c, f", what, f"no field of {s} near ε = {EPS_FIELD}", "not run"))
            continue
        up = solvent_uptake(f)
        verdict = "agrees" if (up > 0) == absorbs and up != 0 else "disagrees"
        c.append(("9 c, f", what, f"mean c − c̄ over the reference sheet (the sign of the "
                  f"volume change) at ε = {f['strain']:.3g}: {up:+.4g}", verdict))
    fn, fg = field_at(nh, EPS_FIELD, FIELD_TOL), field_at(gent, EPS_FIELD, FIELD_TOL)
    what = ("Allen–Cahn, k = 0.5, stretched: the Gent hydrogel contracts much more than the "
            "neo-Hookean one, whose sides stay almost straight")
    if fn and fg and fn.get("u") and fg.get("u"):
        wn, wg = waist(fn), waist(fg)
        c.append(("9 c, f; 12", what, f"width at mid-height y = 0.5 (sheet width 1): neo-Hooke "
                  f"{wn:.3f} at ε = {fn['strain']:.3g}, Gent {wg:.3f} at ε = {fg['strain']:.3g}",
                  "agrees" if wg < wn * (1 - CURVES_SAME) else "disagrees"))
    else:
        c.append(("9 c, f; 12", what, f"no fields of both near ε = {EPS_FIELD}", "not run"))
    for s, who in (("stretch_nh_plane_stress_ch_c1", "neo-Hooke"),
                   ("stretch_gent_plane_stress_ch_c1", "Gent")):
        what = (f"{who} Cahn–Hilliard, k = 0.5, stretched: less solvent in the middle, more "
                "near the clamped top and bottom")
        f = field_at(s, EPS_FIELD, FIELD_TOL)
        if f is None or f.get("c") is None:
            c.append(("9 a, d", what, f"no field of {s} near ε = {EPS_FIELD}", "not run"))
            continue
        mid = band_mean(f, lambda x, y: abs(y - 0.5) <= 0.1)
        edge = band_mean(f, lambda x, y: y <= 0.1 or y >= 0.9)
        c.append(("9 a, d", what, f"mean c for 0.4 ≤ y ≤ 0.6: {mid:.4f}, for y ≤ 0.1 or "
                  f"y ≥ 0.9: {edge:.4f} (c̄ = {f['c_bar']:g}) at ε = {f['strain']:.3g}",
                  "agrees" if mid < f["c_bar"] < edge else "disagrees"))
    return c
