"""uwoc-mj: physics-embodied beam alignment for underwater optical wireless links.

The paper's EKF and LQR (Alalwan et al., IEEE Photonics Journal 12(6), 2020) close the loop
around a MuJoCo model of two robots; docs/architecture.md has the layout and the data flow.
"""

__version__ = "0.1.0"
