"""Images for the gallery from matplotlib figures made without pyplot.

chassisopt draws its figures with the object-oriented API (``matplotlib.figure.Figure``,
never pyplot: no global state, no display backend), so sphinx-gallery's matplotlib
scraper, which looks at pyplot's figure list, does not see them. This scraper
saves every ``Figure`` that an example's code block left in the example's
namespace and that no earlier block saved.
"""

from __future__ import annotations

from pathlib import PurePosixPath
from typing import Any


def figures(block: Any, block_vars: dict[str, Any], gallery_conf: dict[str, Any], **kwargs: Any) -> str:
    """Save the new ``Figure`` objects of *block*'s namespace and return their reST (a sphinx-gallery scraper)."""
    from matplotlib.figure import Figure
    from sphinx_gallery.scrapers import figure_rst

    # one figure may be bound to several names (the block's last expression is kept as one more)
    new = list({id(v): v for v in block_vars["example_globals"].values()
                if isinstance(v, Figure) and not getattr(v, "_gallery_saved", False)}.values())
    paths = []
    for fig, path in zip(new, block_vars["image_path_iterator"]):
        fig.savefig(path, dpi=110)
        fig._gallery_saved = True
        paths.append(PurePosixPath(path))
    return figure_rst(paths, gallery_conf["src_dir"])
