"""Example studies built on :mod:`railvti` (run as ``python -m examples.<name>``).

* :mod:`examples.second_peak_sensitivity`: sensitivity of the 3D track's second
  receptance peak (150-600 Hz) to the assumed track properties
  (``docs/receptance3d.md``, section "Second peak: sensitivity").
* :mod:`examples.passage_convergence`: convergence of a 3D passage's peak results
  with mesh, time step and box.
"""

__all__ = ["passage_convergence", "second_peak_sensitivity"]
