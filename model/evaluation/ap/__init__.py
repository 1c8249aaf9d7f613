"""The AP benchmark: scene models, the two scorers, Precision@k and AP, and the views -> scores pipeline."""
