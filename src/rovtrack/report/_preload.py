"""Imported once by the fork server that starts the figure workers (:func:`.render.render`).

Everything a worker needs is loaded here, and warmed by drawing and saving a tiny figure
(fonts, the mathtext parser, the PDF backend): each worker is then forked ready, instead of
paying this for itself. The fork server is a fresh interpreter that starts no thread, so
forking it is safe. (numba is not loaded: the one figure that needs it, chattering, is among
the light ones that the command's own process draws.)
"""

from __future__ import annotations


def _warm() -> None:
    import io

    from matplotlib.figure import Figure

    from . import saving, style

    with style.context():
        fig = Figure(figsize=(2.0, 1.0), layout="constrained")
        ax = fig.add_subplot()
        ax.plot([0.0, 1.0], [0.0, 1.0])
        ax.set_ylabel("$u_{1}$ [N]")
        ax.set_title(r"$\hat\tau_L$ — RMS")
        fig.suptitle("warm-up")
        saving._freeze_layout(fig)
        fig.savefig(io.BytesIO(), format="raw", dpi=style.PNG_DPI)
        with saving._lean_font_subsetting():
            fig.savefig(io.BytesIO(), format="pdf")


try:
    import mpl_toolkits.mplot3d  # noqa: F401  (the paths figures' 3-D axes)
    from PIL import Image, PngImagePlugin  # noqa: F401

    from . import figures, render  # noqa: F401

    _warm()
except Exception:  # pragma: no cover - a worker then loads what it needs itself
    pass
