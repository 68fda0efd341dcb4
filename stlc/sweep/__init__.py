"""Sweeps: grids of variants × seeds, each (variant, seed) an ordinary run folder.

``sweep_file`` reads and checks a SWEEP.toml into trials; ``trial`` runs one trial in
whatever process it lands in (resuming its folder when there is one); ``engines`` runs the
trials in-process one after another, or as Ray tasks on a local or remote cluster;
``monitor`` prints one line per trial evaluation and the overall ETA; ``report`` turns the
folders into tables and figures.  Ray is optional (``pip install 'stlc[ray]'``) and never a
scheduler of stlc's own: stlc only decides what a trial is and how it resumes.
"""
