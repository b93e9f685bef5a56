"""Process stage: a case's echoes -> products (spectrogram, range-Doppler map, metrics, ISAR images).

Each product is a function ``fn(plan, case)`` of the typed plan (:class:`shipsim.pipeline.plan.Plan`) and the
case's accumulated data (:class:`shipsim.pipeline.run.CaseState`); :data:`PRODUCTS` lists them in the order they
run, so a new product (ISAR image, cadence-velocity diagram) is one function added here.
"""

from __future__ import annotations

import math

import numpy as np

from ..choices import DOFS


def spectrogram_product(plan, case):
    """Micro-Doppler spectrogram of the case (:func:`shipsim.radar.processing.spectrogram`)."""
    from ..radar.processing import spectrogram

    g = plan.stft
    if plan.products.range_bins == "incoherent":
        return spectrogram(None, plan.radar.prf, g.window, g.length, g.hop, g.nfft, incoherent=case.echo)
    return spectrogram(case.slow_time, plan.radar.prf, g.window, g.length, g.hop, g.nfft)


def range_doppler_product(plan, case):
    """Range-Doppler map of the first coherent interval, or None."""
    from ..radar.processing import range_doppler

    if not plan.products.range_doppler or plan.num_pulses < 2:
        return None
    return range_doppler(case.first_cpi, plan.radar.prf)


def metrics_product(plan, case):
    """Micro-Doppler measures (analytic and from the spectrogram) and the motion's standard deviations."""
    from ..radar import processing

    met = case.stats.result()  # processing.doppler_metrics, accumulated block by block
    sg = case.products["spectrogram"]
    met["spectrogram_extent_20db_hz"] = float(processing.spectrogram_spread(sg, 20.0)) if sg.t.size else 0.0
    disp = case.series.displacement
    for j, d in enumerate(DOFS):
        met[f"std_{d}"] = float(np.std(disp[j]))
    if plan.clutter is not None:  # signal-to-clutter and -noise ratios of the ship (radar equation)
        met["snr_reference_db"] = reference_snr_db(plan)[0]
        met["scr_reference_db"] = plan.clutter.summary["scr_reference_db"]
        met["scr_ship_db"] = plan.clutter.summary["scr_ship_db"]
        met["cnr_db"] = plan.clutter.summary["cnr_db"]
    return met


def isar_product(plan, case):
    """ISAR images of the case with their truth (:func:`shipsim.isar.product.isar_case`), or None when the
    scenario does not ask for them (``isar.enabled`` false: no ISAR work)."""
    if plan.isar is None:
        return None
    from ..isar.product import isar_case

    return isar_case(plan.isar, case.echo, plan.t, plan.radar.prf, plan.radar.wavelength, plan.window.spacing,
                     float(plan.window.ranges[0]), plan.window.offsets(plan.num_pulses, plan.block_pulses),
                     plan.reference.two_way_length, plan.switches.motion_compensation, plan.track, case.series,
                     plan.scatterers.positions, plan.radar.position)


#: products in the order they are computed: name -> function(plan, case state) -> value
PRODUCTS = {"spectrogram": spectrogram_product, "rd": range_doppler_product, "metrics": metrics_product,
            "isar": isar_product}


def alias_message(plan, name, met):
    """The aliasing warning of a case, or None."""
    if met["max_abs_hz"] <= plan.radar.prf / 2:
        return None
    return (f"case {name!r}: micro-Doppler reaches {met['max_abs_hz']:.1f} Hz, beyond +-PRF/2 = "
            f"{plan.radar.prf / 2:.1f} Hz: the spectrogram aliases (raise radar.prf_hz"
            f"{'' if plan.switches.motion_compensation else ' or enable processing.motion_compensation'})")


def reference_snr_db(plan):
    """SNR [dB] of the strongest-RCS scatterer at the starting range, from the radar equation; and its index."""
    ref_len = plan.reference.two_way_length
    i_ref = int(np.argmax(plan.scatterers.rcs))
    return float(10 * math.log10(plan.radar.compressed_snr(plan.scatterers.rcs[i_ref], ref_len[0] / 2))), i_ref
