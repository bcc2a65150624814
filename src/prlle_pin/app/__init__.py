"""The application layer: the ``prlle`` command line, the viewer and its web server."""
