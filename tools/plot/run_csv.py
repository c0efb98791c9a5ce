"""Reads the run.csv of `hoclbf run` (docs/simulation.md, Outputs) into column groups.

Columns are named <group>.<signal> (x., u., V., h., delta., c., p.) plus t, status, policy,
iterations, step_us and distance; numbers use the shortest round-trip text, with nan/inf.
"""
import csv

import numpy as np

GROUPS = ("x", "u", "V", "h", "delta", "c", "p")
TEXT_COLUMNS = ("status", "policy")


class RunCsv:
    def __init__(self, path):
        with open(path, newline="") as f:
            reader = csv.reader(f)
            self.header = next(reader)
            rows = list(reader)
        self.path = path
        self.columns = {}
        for j, name in enumerate(self.header):
            cells = [r[j] for r in rows]
            if name in TEXT_COLUMNS:
                self.columns[name] = cells
            else:
                self.columns[name] = np.array([float(c) for c in cells])

    def __len__(self):
        return len(self.columns["t"])

    @property
    def t(self):
        return self.columns["t"]

    def group(self, prefix):
        """[(signal name, values)] of every column named prefix.<signal>, in file order."""
        out = []
        for name in self.header:
            if name.startswith(prefix + "."):
                out.append((name[len(prefix) + 1:], self.columns[name]))
        return out

    def failed_steps(self):
        """Indices of control steps whose status is not ok / reduced_accuracy."""
        return [i for i, s in enumerate(self.columns["status"])
                if s not in ("ok", "reduced_accuracy")]
