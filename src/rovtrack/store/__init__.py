"""Results on disk: run directories written atomically, their files, and their provenance.

- :mod:`.rundir`: a run directory built in a temporary sibling, then renamed into place;
- :mod:`.storage`: reading and writing ``metrics.json``, ``run.json`` and the time series;
- :mod:`.provenance`: the rovtrack version, git commit, dependency versions and date of a result.
"""
