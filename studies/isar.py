"""ISAR images of the LCU 1610 in sea states 3 and 4 at broadside and bow-quartering aspects: data-driven motion
compensation against the ideal, the contrast gain of autofocus, and the ship's length from the image against its
true length over aspect. ``python -m studies.isar [--quick]`` writes docs/results_isar.md and its figures
(included in docs/results.md by ``python -m studies.results``).

The ship is the default LCU 1610 (its hull and the points derived from it, free-space backend), the radar an X-band
9.4 GHz, 300 MHz LFM (0.5 m; 0.72 m with the hann taper) at PRF 500 Hz, 5 km away and 20 m up; the ship at 5 kn
with bow seas from starboard (heading 45 deg). Each record is run once; every compensation is applied to the same
echoes (:func:`shipsim.isar.product.isar_case`).

Length from the image (shipsim.isar.extent): the range profile (the image summed over Doppler, after the noise is
taken out: only pixels 10x above the image's median, less that median) spans, between its first and last cells
above -20 dB of its peak, the scatterers' range extent plus the point response's half-width at each end (1.65 m in
all for two scatterers at the peak's level, with the hann-weighted 300 MHz pulse); each end is placed instead where
the processing's own point response (its window, bandwidth and sampling) passes through the two outermost cells, so
R_ext is the scatterers' extent. For a box of length L and beam B seen at aspect a (the angle between the bow and
the line of sight, known from the track) R_ext = L |cos a| + B |sin a|, so L_est = (R_ext - B |sin a|) / |cos a|
with the beam B = 8.8 m of the class, which needs |cos a| well above 0: an error dR in R_ext (or in the box model of
the ship's outline) is dR / |cos a| in L (11.5 dR at 85 deg), and near broadside the length lies across the line of
sight, where only a top view's cross-range axis would hold it.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from pathlib import Path

import numpy as np

HEADER = "## ISAR images of the landing craft"
LENGTH = 41.1  # [m] LOA of the LCU 1610
BEAM = 8.8
COMPENSATIONS = {"ideal (truth)": ("ideal", "ideal"), "correlation + PGA": ("correlation", "pga"),
                 "correlation + dominant scatterer": ("correlation", "dominant"),
                 "min. entropy + min. entropy": ("entropy", "min_entropy")}


def scenario(sea_state, course_deg, duration, seed=1):
    from shipsim import config

    return config.validate({
        "name": f"isar_ss{sea_state}_course{course_deg:g}", "seed": seed, "duration_s": duration,
        "backend": "free_space", "sea": {"sea_state": sea_state, "spectrum": "ittc", "heading_deg": 45},
        "ship": {"speed_kn": 5}, "geometry": {"range_m": 5000, "course_deg": course_deg},
        "radar": {"bandwidth_hz": 3.0e8, "sampling_rate_hz": 3.6e8, "carrier_hz": 9.4e9, "noise": True,
                  "prf_hz": 500.0},
        "outputs": {"figures": False, "range_doppler": False},
        "cases": [{"name": "all", "dofs": ["surge", "sway", "heave", "roll", "pitch", "yaw"]}],
        "isar": {"enabled": True, "selection": "motion", "window_s": 1.0, "min_window_s": 0.5,
                 "max_window_s": 2.0, "range_alignment": "ideal", "autofocus": "ideal"}})


def _isar(plan, res, spec):
    from shipsim.isar.product import isar_case

    c = res.cases[0]
    series = _series(plan, c)
    return isar_case(spec, c.echo, plan.t, plan.radar.prf, plan.radar.wavelength, plan.window.spacing,
                     float(plan.window.ranges[0]), plan.window.offsets(plan.num_pulses, plan.block_pulses),
                     plan.reference.two_way_length, plan.switches.motion_compensation, plan.track, series,
                     plan.scatterers.positions, plan.radar.position)


def _series(plan, c):
    from shipsim.motion.synthesis import MotionSeries

    return MotionSeries(plan.t, c.motion, c.motion_rate, np.zeros_like(c.motion), tuple(c.dofs))


def length_from_image(image, ranges, aspect, response=None, below_db=20.0, beam=BEAM):
    """(range extent [m], length estimate [m]) of an ISAR image [F, K] on ``ranges`` [m] [K] at ``aspect`` [rad]
    (module docstring): :func:`shipsim.isar.extent.range_extent` of its noise-cleaned profile, corrected for the
    point ``response`` (:func:`shipsim.isar.extent.response_power`; None: uncorrected, the centres of the outermost
    cells above ``below_db``)."""
    from shipsim.isar import extent

    ext, _ = extent.range_extent(extent.range_profile(image), ranges, below_db, response)
    return ext, extent.length_from_extent(ext, aspect, beam)


def length_from_extent(ext, aspect, beam=BEAM):
    """L = (R_ext - B |sin a|) / |cos a| [m] of a range extent ``ext`` [m] at ``aspect`` [rad] (module docstring)."""
    from shipsim.isar import extent

    return extent.length_from_extent(ext, aspect, beam)


def run(out, quick=False):
    """Run the study; write the figures and return the markdown section."""
    from shipsim.isar.extent import half_width, range_extent, range_profile, response_power
    from shipsim.isar.plots import draw_image
    from shipsim.isar.product import result_arrays
    from shipsim.isar.truth import VIEW_TYPES
    from shipsim.pipeline import build
    from shipsim.pipeline.run import run as run_plan
    from shipsim.plotting import new_figure, save_figure

    out = Path(out)
    duration = 6.0 if quick else 20.0
    rows, panels = [], []
    for ss in (3, 4):
        for course, label in ((90.0, "broadside (aspect 90 deg)"), (135.0, "bow-quartering (aspect 45 deg)")):
            plan = build.plan(scenario(ss, course, duration))
            res = run_plan(None, plan=plan)
            aspect = math.radians(180.0 - course)
            resp = response_power(plan.radar.pulse)
            for name, (al, af) in COMPENSATIONS.items():
                if quick and af == "min_entropy":
                    continue
                o = _isar(plan, res, dataclasses.replace(plan.isar, range_alignment=al, autofocus=af))
                ext, est = length_from_image(o["image"][0], o["range"], aspect, resp)
                rows.append(dict(ss=ss, aspect=label, comp=name, start=o["start_s"][0], length=o["length_s"][0],
                                 view=VIEW_TYPES[int(o["view"][0])], om=o["omega_eff_truth"][0],
                                 om_data=o["omega_eff_data"][0], ic0=o["contrast_unfocused"][0],
                                 ic=o["contrast"][0], h=o["entropy"][0], ext=ext, est=est))
                if name == "ideal (truth)":  # the window of maximum contrast, for comparison
                    m = _isar(plan, res, dataclasses.replace(plan.isar, selection="max_contrast", min_pulses=250,
                                                               max_pulses=1000))
                    rows[-1].update(mc_start=m["start_s"][0], mc_length=m["length_s"][0],
                                    mc_om=m["omega_eff_truth"][0], mc_ic=m["contrast"][0])
                if name in ("ideal (truth)", "correlation + PGA"):
                    panels.append((f"SS{ss}, {label.split(' (')[0]}, {name}", result_arrays([o], plan.radar.wavelength)))
    # the length over aspect (sea state 4, the motion rule's window)
    lengths = []
    width20, width3 = half_width(resp, 20.0), half_width(resp, 3.0)
    for aspect_deg in ((25, 65) if quick else (5, 25, 45, 65, 85)):
        plan = build.plan(scenario(4, 180.0 - aspect_deg, duration))
        res = run_plan(None, plan=plan)
        resp = response_power(plan.radar.pulse)
        for name, (al, af) in (("ideal (truth)", ("ideal", "ideal")), ("correlation + PGA", ("correlation", "pga"))):
            o = _isar(plan, res, dataclasses.replace(plan.isar, range_alignment=al, autofocus=af))
            ext0, est0 = length_from_image(o["image"][0], o["range"], math.radians(aspect_deg))
            # the crossings less the response's full width at -20 dB: right only for edges at the peak's level
            cr = range_extent(range_profile(o["image"][0]), o["range"], 20.0)[1]["crossings"]
            est_full = length_from_extent(cr[1] - cr[0] - 2 * width20, math.radians(aspect_deg))
            ext, est = length_from_image(o["image"][0], o["range"], math.radians(aspect_deg), resp)
            pts = float(np.ptp(o["scatterer_range"][0]))  # the truth: the points' own range extent
            lengths.append(dict(aspect=aspect_deg, comp=name, ext0=ext0, est0=est0, ext=ext, est=est, pts=pts,
                                est_full=est_full,
                                est_pts=length_from_extent(pts, math.radians(aspect_deg))))
    fig = new_figure((12.0, 2.9 * math.ceil(len(panels) / 4)))
    axs = []
    for i, (title, (coords, data)) in enumerate(panels):
        ax = fig.add_subplot(math.ceil(len(panels) / 4), 4, i + 1)
        axs.append(ax)
        mesh = draw_image(ax, data, coords, 0, 0, 35.0, labels=False)
        ax.set_title(title, fontsize=7)
        ax.tick_params(labelsize=6)
    if axs:  # one scale for every image: dB re its own peak, 35 dB shown
        fig.colorbar(mesh, ax=axs, label="dB re each image's peak", fraction=0.03)
    fig.suptitle("ISAR images (range from the mean track [m] across, cross-range [m, truth scale] up; red: the "
                 "scatterers' predicted positions)", fontsize=8)
    path = out / "figures" / "isar_lcu1610.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, path, overwrite=True)
    lines = [HEADER, "",
             "Generated by `python -m studies.isar` (shipsim.isar, docs/isar.md): the default LCU 1610 (its hull's "
             f"points, free space), X-band 9.4 GHz, 300 MHz (0.5 m), PRF 500 Hz, {duration:g} s records with thermal "
             "noise, 5 km, 5 kn, bow seas from starboard, seed 1. Each record is imaged once per compensation, all "
             "in the same 1 s window, the one where the truth's effective rotation is largest and steady "
             "(selection: motion), so the contrasts compare. *IC0 -> IC*: contrast before and after autofocus "
             "(after range alignment; the ideal applies the true phase in both); *view*: from the truth's "
             "image-plane normal.", "",
             "| sea state | aspect | compensation | window [s] | view | Omega_eff truth / data [rad/s] | IC0 -> IC | "
             "entropy [nats] | R_ext (corrected) [m] | length est. [m] |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['ss']} | {r['aspect']} | {r['comp']} | {r['start']:.2f} + {r['length']:.2f} | "
                     f"{r['view']} | {r['om']:.4f} / {r['om_data']:.4f} | {r['ic0']:.1f} -> {r['ic']:.1f} | "
                     f"{r['h']:.2f} | {r['ext']:.2f} | {r['est']:.1f} |")
    fin = [r for r in rows if np.isfinite(r["om_data"])]
    errs = [abs(r["om_data"] / r["om"] - 1) for r in fin]
    lines += ["", f"|Omega_eff| from the data (chirp rates, shipsim.isar.scaling): {len(fin)} of {len(rows)} windows "
                  "answered"
              + (f", within {100 * min(errs):.0f} to {100 * max(errs):.0f} % of the truth" if fin else "")
              + "; the others are NaN with a stated reason (the chirp rates do not follow range: on a ship that "
                "rolls about its length the out-of-plane term (2 / lambda) (Omega' . c + (Omega . u) |Omega_eff|) z, "
                "z along the ship, outweighs the range term 2 |Omega_eff|^2 y / lambda; docs/isar.md).", ""]
    lines += ["The window of maximum contrast (0.5-2 s, Martorella and Berizzi 2005, among the windows whose Doppler "
              "spread reaches the record's median, scored by contrast x spread / median; ideal compensation) "
              "against the motion rule's:", "", "| sea state | aspect | motion rule: window [s], Omega_eff [rad/s], "
              "IC | max. contrast: window [s], Omega_eff [rad/s], IC |", "|---|---|---|---|"]
    for r in rows:
        if "mc_start" in r:
            lines.append(f"| {r['ss']} | {r['aspect']} | {r['start']:.2f} + {r['length']:.2f}, {r['om']:.4f}, "
                         f"{r['ic']:.1f} | {r['mc_start']:.2f} + {r['mc_length']:.2f}, {r['mc_om']:.4f}, "
                         f"{r['mc_ic']:.1f} |")
    ratio = [r["mc_om"] / r["om"] for r in rows if "mc_start" in r]
    lines += ["", f"The chosen window's true |Omega_eff| is {min(ratio):.2f} to {max(ratio):.2f} of the motion rule's "
                  "(the largest steady one). The plain maximum contrast chose windows where the rotation nearly "
                  "stalls (0.12 to 0.28 of it in this table before, at commit 506a039: every scatterer in a few "
                  "Doppler cells, a sharp but unresolved image); the Doppler spread rule keeps to the half of the "
                  "record where the data show the ship turning, though the spread is |Omega_eff| times the ship's "
                  "extent across the image, so a top view (cross-range along the ship's 41 m) at a slower rotation can "
                  "win over a side view (cross-range along its height)."]
    gains = [r["ic"] / r["ic0"] for r in rows if r["comp"] != "ideal (truth)"]
    ideal = {(r["ss"], r["aspect"]): r["ic"] for r in rows if r["comp"] == "ideal (truth)"}
    rel = [r["ic"] / ideal[(r["ss"], r["aspect"])] for r in rows if r["comp"] != "ideal (truth)"]
    lines += ["", f"Autofocus changes the contrast by {min(gains):.2f}x to {max(gains):.2f}x (median "
                  f"{float(np.median(gains)):.2f}x: over a 1 s window the residual translation after the mean "
                  "track is nearly a linear phase, a Doppler shift that leaves the contrast as it is, and the "
                  "dominant-scatterer method defocuses where no one scatterer dominates its range cell); the "
                  f"data-driven images reach {min(rel):.2f} to {max(rel):.2f} "
                  "of the contrast of the truth's compensation in the same window (above 1 where the autofocus also "
                  "takes out part of the scatterers' own rotational chirp, which the truth leaves in).", "",
              f"![ISAR images]({path.relative_to(out).as_posix()})", "",
              f"### The ship's length from the image (sea state 4; true length {LENGTH} m)", "",
              "L_est = (R_ext - B |sin a|) / |cos a| with R_ext the range profile's extent above -20 dB (the "
              "noise taken out first: pixels 10x above the image's median), a the aspect (from the track) and "
              f"B = {BEAM} m (the class's beam). *Uncorrected*: R_ext between the centres of the first and last "
              "cells above -20 dB, which holds the point response's half-width at each end (the hann-weighted "
              f"300 MHz response is {2 * width20:.2f} m wide at -20 dB, {2 * width3:.2f} m at -3 dB). *Corrected* "
              "(shipsim.isar.extent.range_extent): each end placed where the processing's own point response "
              "passes through the two outermost cells above -20 dB, so R_ext is the scatterers' extent. *Points' "
              "extent*: the truth, the range extent of the ship's scatterers at the window centre, and the length "
              "the same formula gives from it (what a perfect range measurement would give: the box model's own "
              "error).", "",
              "| aspect [deg] | compensation | uncorrected R_ext [m] | length [m] | error | corrected R_ext [m] | "
              "length est. [m] | error | points' extent (truth) [m] | length from it [m] | its error |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in lengths:
        err0 = (r["est0"] - LENGTH) / LENGTH
        err = (r["est"] - LENGTH) / LENGTH
        err_p = (r["est_pts"] - LENGTH) / LENGTH
        lines.append(f"| {r['aspect']} | {r['comp']} | {r['ext0']:.2f} | {r['est0']:.1f} | {100 * err0:+.1f} % | "
                     f"{r['ext']:.2f} | {r['est']:.1f} | {100 * err:+.1f} % | {r['pts']:.2f} | {r['est_pts']:.1f} | "
                     f"{100 * err_p:+.1f} % |")
    ok = [abs(r["est"] - LENGTH) / LENGTH <= 0.10 for r in lengths if np.isfinite(r["est"])]
    ok0 = [abs(r["est0"] - LENGTH) / LENGTH <= 0.10 for r in lengths if np.isfinite(r["est0"])]
    d0 = [r["ext0"] - r["pts"] for r in lengths]
    d1 = [r["ext"] - r["pts"] for r in lengths]
    worst = max(lengths, key=lambda r: r["aspect"])
    margin = 10.0 - abs(100 * (worst["est_pts"] / LENGTH - 1))  # [%] the box model leaves to the image
    lines += ["", f"Within 10 %: {sum(ok)} of {len(lengths)} corrected estimates ({sum(ok0)} of {len(lengths)} "
                  f"uncorrected). The corrected R_ext is {min(d1):+.2f} to {max(d1):+.2f} m from the points' own "
                  f"extent (uncorrected {min(d0):+.2f} to {max(d0):+.2f} m); it falls short where the outermost "
                  "scatterers are more than 20 dB under the profile's peak (they are not in the extent) or lie within "
                  "a cell of a stronger one. Subtracting the response's full -20 dB width from the profile's "
                  "-20 dB crossings instead (right only where both ends are at the peak's level; the outermost "
                  "scatterers are mostly well under it, where the response is narrower) over-corrects: "
                  f"{100 * min(r['est_full'] / LENGTH - 1 for r in lengths):+.1f} to "
                  f"{100 * max(r['est_full'] / LENGTH - 1 for r in lengths):+.1f} %, "
                  f"{100 * (worst['est_full'] / LENGTH - 1):+.1f} % at {worst['aspect']} deg. Near broadside |cos a| is small (0.087 at 85 deg), so a range-only "
                  "estimate multiplies every error of R_ext by 1 / |cos a| = 11.5 there: at "
                  f"{worst['aspect']} deg the corrected estimate is {100 * (worst['est'] / LENGTH - 1):+.1f} %, "
                  f"of which the box model itself is {100 * (worst['est_pts'] / LENGTH - 1):+.1f} % (the points' own "
                  "extent, from the truth, gives the length to the error in the last column: the hull is not a box, "
                  f"its outermost points are not at the box's corners), which leaves the image {margin:.1f} % "
                  f"({margin / 100 * LENGTH * math.cos(math.radians(worst['aspect'])):.2f} m of R_ext; a range cell "
                  f"is {float(o['range'][1] - o['range'][0]):.2f} m) before the estimate leaves 10 %. "
                  "The length there lies across the line of sight, and a side view (the roll-driven image of a ship "
                  "seen broadside, cross-range = height) does not hold it at all.", ""]
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m studies.isar", description=__doc__.splitlines()[0])
    p.add_argument("--out", default="docs")
    p.add_argument("--quick", action="store_true")
    a = p.parse_args(argv)
    text = run(a.out, a.quick)
    path = Path(a.out) / "results_isar.md"
    path.write_text(text + "\n")
    print(text)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
