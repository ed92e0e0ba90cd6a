"""Parameter sweeps: many runs of one base config over axes of config keys (spec), run
resumably on any executor (run), gathered into one table (results) and plotted (plot)."""
