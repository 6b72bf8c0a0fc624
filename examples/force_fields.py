"""The attractive and repulsive force fields of the trap scenario (paper Fig. 8a, 8b),
and the directive force a prior path adds (Fig. 8e).

Attractive: alpha (s_G - s), saturated far from the goal. Repulsive: beta_i (s - s_ob_i)
/ |s - s_ob_i|^4, measured from the car's footprint. Directive: the unit vector of the
prior-path segment nearest under the elliptic distance of eq. 3.

Run: python examples/force_fields.py [OUT_DIR]   (default: example-out/)
"""

import sys
from pathlib import Path

import numpy as np

import apapf
from apapf import plotting

out = Path(sys.argv[1] if len(sys.argv) > 1 else "example-out")
out.mkdir(parents=True, exist_ok=True)

scenario = apapf.load_scenario("trap")
naive = apapf.sample_field(scenario, nx=30, ny=18)
plotting.save_field_png(scenario, naive, out / "fields_naive.png")

# A hand-made prior path around the U (APA-APF finds one with RRT).
x0, y0, _ = scenario.start
g = scenario.goal
prior = np.array([[x0, y0], [30.0, 50.0], [70.0, 50.0], [g["x"], g["y"]]])
guided = apapf.sample_field(scenario, nx=30, ny=18, prior=prior)
plotting.save_field_png(scenario, guided, out / "fields_with_prior.png")

mag = np.linalg.norm(naive["repulsive"], axis=-1)
print(f"repulsive |F| over free cells: max {mag[naive['free']].max():.3g}, median {np.median(mag[naive['free']]):.3g}")
print(f"figures in {out}/")
