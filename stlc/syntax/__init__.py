"""The front end: ``.stl`` text → typed AST (``parser``), and back to text (``printer``)."""
