"""MkDocs hook: the docstrings' reST roles (:func:`x`, :class:`x`, ...) shown as plain code in the API pages."""

import re

ROLE = re.compile(r":(?:func|class|meth|data|attr|mod|obj|exc):(<code>)")
LITERAL_INTRO = re.compile(r"::(</p>)")


def on_page_content(html, page, config, files):
    return LITERAL_INTRO.sub(r":\1", ROLE.sub(r"\1", html))
