"""Research tools of the training recipe: the proxy, its AP, the experiment log, bin-reading sweeps and error breakdowns."""
