"""The harmonic order: an a posteriori error estimate and the adaptive choice."""
from __future__ import annotations

import numpy as np

from .model import DesignModel


def estimated_quantities(dm: DesignModel) -> tuple[str, ...]:
    """The response quantities the problem's objective and constraints read (what the HB error estimate watches)."""
    return dm.response_quantities


def hb_error_estimate(dm: DesignModel, zetas, reference: DesignModel | None = None) -> dict:
    """A posteriori error of the harmonic balance at order H: twice the largest change, from order H
    to H + 2, of the response quantities the problem uses (:func:`estimated_quantities`: e.g. the peak for
    the dynamic limits, the RMS or the peak and minimum for the quiet shaft), divided by the mesh load
    (dynamic-factor units), over the given designs, speeds and meshes.

    The factor 2 makes it a bound when going to H + 2 at least halves the error (spectral
    convergence; tests check it against time integration).  Returns {"order", "reference_order",
    "error_estimate", "worst": (design index, speed, mesh, quantity)}.
    """
    ref = reference or DesignModel(dm.gm, dm.prob, dm.hb_order + 2)
    eta, worst = 0.0, None
    for k, z in enumerate(np.atleast_2d(zetas)):
        for i, (ra, rb) in enumerate(zip(dm.response_metrics(z), ref.response_metrics(z), strict=False)):
            for j, W in enumerate(dm.W):
                for key in estimated_quantities(dm):
                    e = abs(ra[j][key] - rb[j][key]) / W
                    if e > eta:
                        eta, worst = e, (k, float(dm.prob.speeds[i]), dm.mesh_names[j], key)
    return {"order": dm.hb_order, "reference_order": ref.hb_order, "error_estimate": 2.0 * eta, "worst": worst,
            "quantities": list(estimated_quantities(dm))}


def adapt_hb_order(dm: DesignModel, zetas, progress=None) -> tuple[DesignModel, list[dict]]:
    """The smallest order H >= dm's whose error estimate at `zetas` is <= solver.hb_tol (steps of 2,
    up to solver.hb_order_max).  Returns the design model at that order and the estimates tried."""
    say = progress or (lambda msg: None)
    tol, hmax = dm.prob.solver["hb_tol"], dm.prob.solver["hb_order_max"]
    hist = []
    while True:
        nxt = DesignModel(dm.gm, dm.prob, dm.hb_order + 2)
        nxt.limit_scale = dm.limit_scale.copy()
        est = hb_error_estimate(dm, zetas, nxt)
        est["accepted"] = est["error_estimate"] <= tol
        hist.append(est)
        say(f"harmonic order {dm.hb_order}: error estimate {est['error_estimate']:.2e} (vs order {nxt.hb_order}; "
            f"tolerance {tol:g})" + ("" if est["accepted"] else " - raising the order"))
        if est["accepted"]:
            return dm, hist
        if nxt.hb_order + 2 > hmax:
            est["note"] = f"order {nxt.hb_order} is the largest allowed (solver.hb_order_max = {hmax}); its estimate is not available"
            return nxt, hist
        dm = nxt
