"""How a run is recorded and run: one room for the machinery every study shares.

* :mod:`._io` — atomic writes, the record of files a run wrote, the manifest and its check;
* :mod:`.identity` — code hash and version, canonical keys and digests of parameters;
* :mod:`.parallel` — resumable chunks on local processes or a Dask cluster;
* :mod:`.provenance` — ``provenance.json`` (commit, versions, configuration);
* :mod:`.optuna_storage` — Optuna journal-file and PostgreSQL storages, recovery of
  interrupted trials; :mod:`.optuna_background` — Optuna studies in a background process;
* :mod:`.report` — the one-page HTML report of every study's results.

Nothing here knows a study's science; the science subpackages may use
:mod:`.identity`, :mod:`._io`, :mod:`.parallel` and :mod:`.optuna_storage` (running and
caching their own work) but never :mod:`.provenance` or :mod:`.report` (recording a
study is the workflows' job). See docs/architecture.md.
"""
