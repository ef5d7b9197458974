"""Sweeps and Monte-Carlo dispersions of a command's figures (``spacearm sweep SPEC.toml``).

A sweep runs one command (``torques``, ``simulate``, ``plan``, ``verify``) on many samples of
its uncertain parameters and keeps a row of figures per sample:

* :mod:`.spec`: the TOML spec, checked before any work (:class:`~.spec.SweepSpecError`), and
  :mod:`.parameters`: what can be swept;
* :mod:`.draws`: the samples, grids and seeded draws (physically consistent, or refused);
* :mod:`.links`: a link's mass, CoM or inertia changed in the URDF's text;
* :mod:`.commands`: the outputs, the job and one sample's row; :mod:`.runners`: the library
  functions behind each command; :mod:`.first_samples`: a spec whose options fail every sample
  alike, refused on its first samples before the workers start;
* :mod:`.engine`: chunks of samples run in process or on Dask (``dask.distributed``);
* :mod:`.results`: part files written as chunks finish, resumed, joined into Parquet and CSV;
  :mod:`.worst`: the worst sample's URDF, marked, never replacing a file of the user's;
* :mod:`.summary`: percentiles, shares past the limits, the worst sample, the plot.
"""

from __future__ import annotations
