"""The studies: one package per paper, the same shape for each.

* ``capi_doya_2005/``, ``zhang_arm/``, ``zhang_transport/``: ``driver`` (``reproduce``,
  ``build_report``), ``claims`` (measurements and claims), ``figures`` (the paper's figures and
  the report page), ``explain`` (what may explain a failing claim) where needed.
* ``reproduce.py``: the ``REPRODUCERS`` registry (paper name -> package).
* ``claims.py``: ``Claim``, ``write_claims`` and the statistics every study uses.

The configs the drivers start from are the presets (``evobrains/presets/*.toml``).
"""
