"""The therapist's web page (``naomi web``): one page served by naomi, a client of the
daemon's bus like any other (see :mod:`app.web.server`)."""
