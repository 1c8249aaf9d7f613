# The engine's first world (docs/DATA.md): one 0.8 m square table, cameras 0.4-0.9 m around a D435,
# one structured-light noise model, objects within 0.12 m of the table's centre. The splits train,
# seen, similar and novel are made in it, so that their figures stay comparable across versions.
classic: true
