"""Post-processing (numpy/scipy/pandas/matplotlib; no LAMMPS, no matplotlib at import).

Figures of one sample record and pictures of networks (:mod:`.sample_plots`, :mod:`.snapshot`);
ensemble statistics, exponents with bootstrap errors over seeds, finite-size collapses and the
paper's figures of a table of relaxed states (:mod:`.table`, :mod:`.critical`,
:mod:`.ensemble`, :mod:`.scaling`, :mod:`.bending`), written by :func:`.report.report`
(``lmpfiber report``). See docs/analysis.md.
"""
