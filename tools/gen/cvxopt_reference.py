#!/usr/bin/python3
"""CVXOPT reference suite for hoclbf::conic.

Generates random feasible, bounded conic problems of mixed shapes, solves each with
cvxopt.solvers.coneqp, and writes every problem that CVXOPT solves to 'optimal' as a hoclbf
conic problem file (docs/conic-json.md) with a "reference" block holding CVXOPT's objective,
x, s and z. Output is deterministic for a given --seed and --count.

    /usr/bin/python3 tools/gen/cvxopt_reference.py OUT_DIR [--seed 1] [--count 520]
                                                   [--examples examples/problems]

File names say what the C++ test needs to group and report results:
    p0042_socp_n37_m51_dense.json     index, kind (lp | qp | socp), sizes, and the backend
                                       Settings::Backend::Automatic picks (dense when
                                       n + m <= 200, sparse otherwise)
    ex_control_step_socp_n15_m27_dense.json   an example file from --examples

Problem construction (why each problem has a finite optimum):
  * primal strict feasibility: pick x0 and a slack s0 in the interior of K, set b = A x0 + s0;
  * dual strict feasibility: pick z0 in the interior of K* (free on zero-cone rows) and x1,
    set q = -(P x1 + A' z0). A strictly feasible primal-dual pair means the optimum is
    attained (strong duality), whatever the rank of P.
  * CVXOPT also needs rank([P; A_eq; G]) = n and rank(A_eq) = p: equalities are fewer than n,
    and problems whose P is singular get at least n inequality rows or box rows.
"""

import argparse
import hashlib
import json
import math
import os
import sys
import time

import numpy as np

try:
    import cvxopt
    from cvxopt import matrix, spmatrix, solvers
except ImportError:  # pragma: no cover - configure time checks this too
    sys.exit("cvxopt_reference.py: python3-cvxopt is required (apt-get install python3-cvxopt)")

DENSE_MAX_SIZE = 200  # hoclbf::conic::Settings::dense_max_size default
FORMAT = "hoclbf.conic/1"
# Tighter than CVXOPT's defaults (1e-7/1e-6/1e-7) so that its own error sits well below the
# 1e-6 relative objective agreement the C++ test asks for. The full-KKT 'ldl' solver reaches
# these on LPs, where the default Cholesky reductions stop early on "singular KKT matrix".
CVXOPT_OPTIONS = {"show_progress": False, "abstol": 1e-10, "reltol": 1e-10, "feastol": 1e-10,
                  "maxiters": 200}
# The large problems use CVXOPT's default reductions ('chol2' is sparse; 'ldl' would factor a
# dense (n+m)^2 matrix) and stop at 1e-8, still two orders below the test's tolerance.
CVXOPT_OPTIONS_LARGE = {"show_progress": False, "abstol": 1e-8, "reltol": 1e-8, "feastol": 1e-8,
                        "maxiters": 200}


# ---- problem representation ---------------------------------------------------------------
#
# Internally a problem is kept in CVXOPT's order: equalities (A_eq x = b_eq), then the
# nonnegative rows of G, then the SOC blocks of G. 'blocks' then says in which order the
# rows appear in the hoclbf file, where the cones may be interleaved arbitrarily.


class Problem:
    def __init__(self, n, P, q, Aeq, beq, Gl, hl, Gq, hq, soc_dims):
        self.n = n
        self.P = P  # scipy-free: dense numpy arrays or (rows, cols, vals) triplets
        self.q = q
        self.Aeq, self.beq = Aeq, beq
        self.Gl, self.hl = Gl, hl
        self.Gq, self.hq = Gq, hq
        self.soc_dims = soc_dims


def triplets_of(M):
    """(rows, cols, vals) of a dense numpy matrix or a triplet tuple, with zeros dropped for
    dense input."""
    if isinstance(M, tuple):
        return M
    r, c = np.nonzero(M)
    return r, c, M[r, c]


def to_spmatrix(M, rows, cols):
    r, c, v = triplets_of(M)
    return spmatrix([float(x) for x in v], [int(x) for x in r], [int(x) for x in c], (rows, cols))


# ---- random generation --------------------------------------------------------------------


def interior_soc(rng, dim, margin):
    u = rng.standard_normal(dim - 1)
    return np.concatenate(([np.linalg.norm(u) + margin], u))


def random_psd(rng, n, kind):
    """A PSD n x n matrix: 'strict' (positive definite), 'singular' (rank < n) or 'diag'
    (diagonal with some zeros)."""
    if kind == "diag":
        d = rng.uniform(0.0, 2.0, n)
        d[rng.random(n) < 0.4] = 0.0
        return np.diag(d)
    r = max(1, int(rng.integers(1, n + 1)) if kind == "singular" else n)
    if kind == "singular":
        r = max(1, min(r, n - 1))
    F = rng.standard_normal((r, n)) / math.sqrt(max(r, 1))
    P = F.T @ F
    if kind == "strict":
        P += rng.uniform(0.01, 1.0) * np.eye(n)
    return 0.5 * (P + P.T)


def random_dense_problem(rng, kind):
    """A small or medium dense problem: n in [5, 150], log-uniform."""
    n = int(round(math.exp(rng.uniform(math.log(5), math.log(150)))))
    p = int(rng.integers(0, max(1, n // 3) + 1))
    if kind == "lp":
        pkind = "zero"
    else:
        pkind = rng.choice(["strict", "strict", "singular", "diag"])
    P = np.zeros((n, n)) if pkind == "zero" else random_psd(rng, n, pkind)

    n_socs = int(rng.integers(1, 6)) if kind == "socp" else 0
    soc_dims = []
    for _ in range(n_socs):
        # Mostly small cones, sometimes dimension 1 (t >= 0) or a larger one.
        u = rng.random()
        soc_dims.append(1 if u < 0.05 else int(rng.integers(2, 6)) if u < 0.7 else int(rng.integers(6, 16)))
    use_ball = kind == "socp" and rng.random() < 0.3
    n_l = int(rng.integers(0, 2 * n + 1))
    singular = pkind != "strict"
    use_box = singular and rng.random() < 0.5
    if singular and not use_box and n_l + sum(soc_dims) < n:
        n_l = n - sum(soc_dims) + int(rng.integers(0, n // 2 + 1))

    x0 = rng.standard_normal(n)
    Aeq = rng.standard_normal((p, n))
    beq = Aeq @ x0

    Gl = rng.standard_normal((n_l, n))
    if use_box:
        Gl = np.vstack([Gl, np.eye(n), -np.eye(n)])
    sl = rng.uniform(0.1, 2.0, Gl.shape[0])
    hl = Gl @ x0 + sl

    Gq_rows, hq = [], []
    for d in soc_dims:
        G = rng.standard_normal((d, n))
        s0 = interior_soc(rng, d, rng.uniform(0.1, 1.0))
        Gq_rows.append(G)
        hq.append(G @ x0 + s0)
    if use_ball:
        # ||x|| <= R as the SOC (R, x): rows [0; -I], h = [R; 0].
        R = np.linalg.norm(x0) + rng.uniform(0.5, 2.0)
        G = np.vstack([np.zeros((1, n)), -np.eye(n)])
        Gq_rows.append(G)
        hq.append(np.concatenate(([R], np.zeros(n))))
        soc_dims.append(n + 1)
    Gq = np.vstack(Gq_rows) if Gq_rows else np.zeros((0, n))
    hq = np.concatenate(hq) if hq else np.zeros(0)

    # Dual strict feasibility: z0 interior of K* (the cones are self-dual), y free.
    y0 = rng.standard_normal(p)
    zl = rng.uniform(0.1, 2.0, Gl.shape[0])
    zq = np.concatenate([interior_soc(rng, d, rng.uniform(0.1, 1.0)) for d in soc_dims]) if soc_dims else np.zeros(0)
    x1 = rng.standard_normal(n)
    q = -(P @ x1 + Aeq.T @ y0 + Gl.T @ zl + Gq.T @ zq)
    return Problem(n, P, q, Aeq, beq, Gl, hl, Gq, hq, soc_dims)


def random_sparse_rows(rng, rows, n, per_row):
    r = np.repeat(np.arange(rows), per_row)
    c = rng.integers(0, n, rows * per_row)
    # Deduplicate (row, col) pairs so the triplets are a valid pattern.
    keys = np.unique(r * n + c)
    r, c = keys // n, keys % n
    return r, c, rng.standard_normal(len(r))


def sparse_matvec(T, x, rows):
    r, c, v = T
    out = np.zeros(rows)
    np.add.at(out, r, v * x[c])
    return out


def sparse_rmatvec(T, y, cols):
    r, c, v = T
    out = np.zeros(cols)
    np.add.at(out, c, v * y[r])
    return out


def stack_triplets(parts):
    """Stacks triplet blocks [(T, rows), ...] vertically."""
    rr, cc, vv, off = [], [], [], 0
    for (r, c, v), rows in parts:
        rr.append(r + off)
        cc.append(c)
        vv.append(v)
        off += rows
    return np.concatenate(rr), np.concatenate(cc), np.concatenate(vv)


def random_sparse_problem(rng, kind, n):
    """A large sparse problem to exercise the sparse KKT backend: a few nonzeros per row,
    many small SOCs; box rows (LP) or a strictly convex P (QP, SOCP) for CVXOPT's rank
    condition."""
    p = n // 10
    x0 = rng.standard_normal(n)
    if kind == "lp":
        P = (np.zeros(0, int), np.zeros(0, int), np.zeros(0))
    else:
        # P = F'F + diag(d): sparse and PSD, strictly convex when d > 0.
        k = n // 2
        F = random_sparse_rows(rng, k, n, 3)
        FtF = {}
        for row in range(k):
            idx = np.nonzero(F[0] == row)[0]
            for a in idx:
                for b in idx:
                    i, j = int(F[1][a]), int(F[1][b])
                    if i <= j:
                        FtF[(i, j)] = FtF.get((i, j), 0.0) + F[2][a] * F[2][b]
        d = rng.uniform(0.01, 1.0, n)
        for i in range(n):
            FtF[(i, i)] = FtF.get((i, i), 0.0) + d[i]
        keys = sorted(FtF)
        upper = (np.array([i for i, _ in keys]), np.array([j for _, j in keys]),
                 np.array([FtF[key] for key in keys]))
        # Symmetric full matrix for CVXOPT and for q; the file stores the upper triangle.
        off = upper[0] != upper[1]
        P = (np.concatenate([upper[0], upper[1][off]]), np.concatenate([upper[1], upper[0][off]]),
             np.concatenate([upper[2], upper[2][off]]))

    Aeq = random_sparse_rows(rng, p, n, 4)
    beq = sparse_matvec(Aeq, x0, p)

    n_l_random = n // 2
    Gl_rand = random_sparse_rows(rng, n_l_random, n, 4)
    if kind == "lp":
        # Box rows give rank([A; G]) = n, which CVXOPT needs when P = 0.
        eye = (np.arange(n), np.arange(n), np.ones(n))
        neye = (np.arange(n), np.arange(n), -np.ones(n))
        Gl = stack_triplets([(Gl_rand, n_l_random), (eye, n), (neye, n)])
        n_l = n_l_random + 2 * n
    else:
        Gl, n_l = Gl_rand, n_l_random
    hl = sparse_matvec(Gl, x0, n_l) + rng.uniform(0.1, 2.0, n_l)

    soc_dims = []
    if kind == "socp":
        soc_dims = [int(rng.integers(2, 9)) for _ in range(n // 8)]
    n_q = sum(soc_dims)
    Gq = random_sparse_rows(rng, n_q, n, 3)
    sq = np.concatenate([interior_soc(rng, d, rng.uniform(0.1, 1.0)) for d in soc_dims]) if soc_dims else np.zeros(0)
    hq = sparse_matvec(Gq, x0, n_q) + sq

    y0 = rng.standard_normal(p)
    zl = rng.uniform(0.1, 2.0, n_l)
    zq = np.concatenate([interior_soc(rng, d, rng.uniform(0.1, 1.0)) for d in soc_dims]) if soc_dims else np.zeros(0)
    x1 = rng.standard_normal(n)
    q = -(sparse_matvec(P, x1, n) + sparse_rmatvec(Aeq, y0, n) + sparse_rmatvec(Gl, zl, n)
          + sparse_rmatvec(Gq, zq, n))
    return Problem(n, P, q, Aeq, beq, Gl, hl, Gq, hq, soc_dims)


def rows_of(M):
    return M.shape[0] if not isinstance(M, tuple) else None


# ---- solving with CVXOPT ------------------------------------------------------------------


def solve_cvxopt(prob, n_eq, n_l, n_q, large=False):
    n = prob.n
    P = to_spmatrix(prob.P, n, n)
    G = to_spmatrix(stack_any([(prob.Gl, n_l), (prob.Gq, n_q)], n), n_l + n_q, n)
    h = matrix(np.concatenate([prob.hl, prob.hq]).astype(float))
    dims = {"l": n_l, "q": list(prob.soc_dims), "s": []}
    kwargs = {}
    if n_eq > 0:
        kwargs["A"] = to_spmatrix(prob.Aeq, n_eq, n)
        kwargs["b"] = matrix(np.asarray(prob.beq, dtype=float))
    try:
        sol = solvers.coneqp(P, matrix(np.asarray(prob.q, dtype=float)), G, h, dims, 
                             kktsolver=None if large else "ldl",
                             options=dict(CVXOPT_OPTIONS_LARGE if large else CVXOPT_OPTIONS),
                             **kwargs)
    except (ValueError, ArithmeticError) as e:  # singular KKT system, rank conditions
        return {"status": "error: %s" % e}
    return sol


def stack_any(parts, n):
    """Stacks dense or triplet blocks [(M, rows), ...] into one triplet block."""
    return stack_triplets([(triplets_of(M), rows) for M, rows in parts if rows > 0]) if any(
        rows > 0 for _, rows in parts) else (np.zeros(0, int), np.zeros(0, int), np.zeros(0))


# ---- writing hoclbf files -----------------------------------------------------------------


def random_blocks(rng, n_eq, n_l, soc_dims):
    """The file's cone order: equalities and orthant rows split into chunks, all blocks
    shuffled. Returns [(type, dim, cvxopt_row_offset)]."""
    blocks = []

    def chunks(total, offset, ctype):
        while total > 0:
            k = int(rng.integers(1, total + 1)) if rng.random() < 0.5 else total
            blocks.append((ctype, k, offset))
            offset += k
            total -= k

    chunks(n_eq, 0, "zero")
    chunks(n_l, n_eq, "nonnegative")
    off = n_eq + n_l
    for d in soc_dims:
        blocks.append(("soc", d, off))
        off += d
    order = rng.permutation(len(blocks))
    return [blocks[i] for i in order]


def file_text(doc):
    """Same layout as the C++ writer: top-level keys and their object members one per line,
    arrays on one line. json.dumps writes floats in the shortest form that reads back exactly."""
    lines = ["{"]
    items = list(doc.items())
    for k, (key, value) in enumerate(items):
        comma = "," if k + 1 < len(items) else ""
        if isinstance(value, dict) and value:
            lines.append("  %s: {" % json.dumps(key))
            sub = list(value.items())
            for j, (sk, sv) in enumerate(sub):
                lines.append("    %s: %s%s" % (json.dumps(sk), dumps(sv), "," if j + 1 < len(sub) else ""))
            lines.append("  }" + comma)
        else:
            lines.append("  %s: %s%s" % (json.dumps(key), dumps(value), comma))
    lines.append("}")
    return "\n".join(lines) + "\n"


def dumps(v):
    return json.dumps(v, separators=(",", ":"), allow_nan=False)


def floats(a):
    return [float(x) for x in a]


def hoclbf_document(name, prob, sol, rng, solver_name):
    n = prob.n
    n_eq = len(prob.beq)
    n_l = len(prob.hl)
    n_q = len(prob.hq)
    m = n_eq + n_l + n_q
    blocks = random_blocks(rng, n_eq, n_l, prob.soc_dims)

    # Rows of the CVXOPT system in CVXOPT order, then permuted into file order.
    A_all = stack_any([(prob.Aeq, n_eq), (prob.Gl, n_l), (prob.Gq, n_q)], n)
    b_all = np.concatenate([prob.beq, prob.hl, prob.hq])
    x = np.array(sol["x"]).ravel()
    y = np.array(sol["y"]).ravel() if n_eq > 0 else np.zeros(0)
    s_ineq = np.array(sol["s"]).ravel()
    z_ineq = np.array(sol["z"]).ravel()
    s_all = np.concatenate([np.zeros(n_eq), s_ineq])
    z_all = np.concatenate([y, z_ineq])

    perm = np.concatenate([np.arange(off, off + dim) for _, dim, off in blocks]) if blocks else np.zeros(0, int)
    new_row = np.empty(m, dtype=int)
    new_row[perm] = np.arange(m)
    r, c, v = A_all
    order = np.lexsort((new_row[r], c))  # CSC order: by column, then row
    A_rows, A_cols, A_vals = new_row[r][order], c[order], v[order]

    pr, pc, pv = triplets_of(prob.P)
    keep = pr <= pc
    pr, pc, pv = pr[keep], pc[keep], pv[keep]
    porder = np.lexsort((pr, pc))
    pr, pc, pv = pr[porder], pc[porder], pv[porder]

    return {
        "format": FORMAT,
        "name": name,
        "n": n,
        "m": m,
        "P": {"rows": [int(i) for i in pr], "cols": [int(i) for i in pc], "vals": floats(pv)},
        "q": floats(prob.q),
        "A": {"rows": [int(i) for i in A_rows], "cols": [int(i) for i in A_cols], "vals": floats(A_vals)},
        "b": floats(b_all[perm]),
        "cones": [{"type": t, "dim": int(d)} for t, d, _ in blocks],
        "reference": {
            "solver": solver_name,
            "objective": float(sol["primal objective"]),
            "x": floats(x),
            "s": floats(s_all[perm]),
            "z": floats(z_all[perm]),
        },
    }


def kind_of(P_nnz, soc_dims):
    if soc_dims:
        return "socp"
    return "qp" if P_nnz > 0 else "lp"


# ---- examples ----------------------------------------------------------------------------


def read_hoclbf_file(path):
    """A hoclbf conic problem file as a Problem in CVXOPT order, plus the file's own block
    order (so the reference can be mapped back)."""
    with open(path) as f:
        doc = json.load(f)
    n, m = doc["n"], doc["m"]
    P = doc.get("P", {"rows": [], "cols": [], "vals": []})
    pr, pc, pv = np.array(P["rows"], int), np.array(P["cols"], int), np.array(P["vals"], float)
    off = pr != pc
    Pfull = (np.concatenate([pr, pc[off]]), np.concatenate([pc, pr[off]]), np.concatenate([pv, pv[off]]))
    A = doc["A"]
    ar, ac, av = np.array(A["rows"], int), np.array(A["cols"], int), np.array(A["vals"], float)
    b = np.array(doc["b"], float)
    groups = {"zero": [], "nonnegative": [], "soc": []}
    row = 0
    for cone in doc["cones"]:
        groups[cone["type"]].append((row, cone["dim"]))
        row += cone["dim"]
    assert row == m, path

    def take(blocks):
        rows = np.concatenate([np.arange(r0, r0 + d) for r0, d in blocks]) if blocks else np.zeros(0, int)
        pos = -np.ones(m, int)
        pos[rows] = np.arange(len(rows))
        sel = pos[ar] >= 0
        return (pos[ar][sel], ac[sel], av[sel]), b[rows], len(rows)

    Aeq, beq, _ = take(groups["zero"])
    Gl, hl, _ = take(groups["nonnegative"])
    Gq, hq, _ = take(groups["soc"])
    prob = Problem(n, Pfull, np.array(doc["q"], float), Aeq, beq, Gl, hl, Gq, hq,
                   [d for _, d in groups["soc"]])
    return doc, prob


def reference_for_example(path, solver_name):
    doc, prob = read_hoclbf_file(path)
    n_eq, n_l, n_q = len(prob.beq), len(prob.hl), len(prob.hq)
    sol = solve_cvxopt(prob, n_eq, n_l, n_q)
    if sol["status"] != "optimal":
        return None, sol["status"]
    # Map CVXOPT's (y; z) and s back to the file's row order.
    m = doc["m"]
    s_file, z_file = np.zeros(m), np.zeros(m)
    y = np.array(sol["y"]).ravel() if n_eq else np.zeros(0)
    z = np.array(sol["z"]).ravel()
    s = np.array(sol["s"]).ravel()
    counters = {"zero": 0, "nonnegative": 0, "soc": 0}
    row = 0
    for cone in doc["cones"]:
        t, d = cone["type"], cone["dim"]
        k = counters[t]
        if t == "zero":
            z_file[row:row + d] = y[k:k + d]
        elif t == "nonnegative":
            z_file[row:row + d] = z[k:k + d]
            s_file[row:row + d] = s[k:k + d]
        else:
            z_file[row:row + d] = z[n_l + k:n_l + k + d]
            s_file[row:row + d] = s[n_l + k:n_l + k + d]
        counters[t] = k + d
        row += d
    out = {key: doc[key] for key in doc if key not in ("reference", "settings")}
    out["reference"] = {"solver": solver_name, "objective": float(sol["primal objective"]),
                        "x": floats(np.array(sol["x"]).ravel()), "s": floats(s_file),
                        "z": floats(z_file)}
    return out, "optimal"


# ---- driver ------------------------------------------------------------------------------


def choose_shape(rng, index, count):
    """Mostly small dense problems, some medium ones past the dense/sparse switch, and a
    handful of large sparse ones spread evenly over the run."""
    n_big = min(6, count // 80)  # small trial runs (--count 20) stay quick
    big_every = max(1, count // max(n_big, 1))
    if n_big and index % big_every == big_every // 2 and index // big_every < n_big:
        k = index // big_every
        kind = ["lp", "qp", "socp"][k % 3]
        # CVXOPT factors SOC problems densely (kkt_chol, O(n^3) per iteration): n = 1000
        # takes ~15 s here, n = 2000 several minutes, so the SOCPs stay at n = 1000.
        return ("big", kind, 1000 if kind == "socp" else 2000 + 500 * (k // 3))
    u = rng.random()
    kind = "lp" if u < 0.3 else "qp" if u < 0.6 else "socp"
    return ("dense", kind, None)


def sha256_of(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out_dir")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--count", type=int, default=520, help="problems to write (CVXOPT-optimal)")
    ap.add_argument("--examples", help="also write references for every *.json here")
    ap.add_argument("--skip-if-current", action="store_true",
                    help="do nothing when OUT_DIR holds the output of this script, seed and count")
    args = ap.parse_args()

    solver_name = "cvxopt %s coneqp" % cvxopt.__version__
    examples = sorted(os.path.join(args.examples, f) for f in os.listdir(args.examples)
                      if f.endswith(".json")) if args.examples else []
    stamp = {"script": sha256_of(__file__), "seed": args.seed, "count": args.count,
             "cvxopt": cvxopt.__version__,
             "examples": {os.path.basename(p): sha256_of(p) for p in examples}}
    os.makedirs(args.out_dir, exist_ok=True)
    manifest_path = os.path.join(args.out_dir, "manifest.json")
    if args.skip_if_current and os.path.exists(manifest_path):
        with open(manifest_path) as f:
            old = json.load(f)
        if old.get("stamp") == stamp and all(
                os.path.exists(os.path.join(args.out_dir, name)) for name in old.get("files", [])):
            print("cvxopt_reference: %s is up to date (%d files)" % (args.out_dir, len(old["files"])))
            return 0
    # A stale file from an earlier seed or count would be tested as if it belonged here.
    for f in os.listdir(args.out_dir):
        if f.endswith(".json"):
            os.remove(os.path.join(args.out_dir, f))

    t_start = time.time()
    written, dropped, index = [], [], 0
    while len(written) < args.count:
        rng = np.random.default_rng([args.seed, index])
        scale, kind, n_big = choose_shape(rng, index, args.count)
        prob = random_sparse_problem(rng, kind, n_big) if scale == "big" else random_dense_problem(rng, kind)
        n_eq, n_l, n_q = len(prob.beq), len(prob.hl), len(prob.hq)
        m = n_eq + n_l + n_q
        t0 = time.time()
        sol = solve_cvxopt(prob, n_eq, n_l, n_q, large=scale == "big")
        dt = time.time() - t0
        if sol["status"] != "optimal":
            dropped.append((index, sol["status"]))
        else:
            pnnz = len(triplets_of(prob.P)[2])
            kind_name = kind_of(pnnz, prob.soc_dims)
            backend = "dense" if prob.n + m <= DENSE_MAX_SIZE else "sparse"
            name = "p%04d_%s_n%d_m%d_%s" % (index, kind_name, prob.n, m, backend)
            doc = hoclbf_document(name, prob, sol, rng, solver_name)
            with open(os.path.join(args.out_dir, name + ".json"), "w") as f:
                f.write(file_text(doc))
            written.append(name + ".json")
            if scale == "big":
                print("cvxopt_reference: %s solved by CVXOPT in %.1f s" % (name, dt), flush=True)
        index += 1

    for path in examples:
        doc, status = reference_for_example(path, solver_name)
        stem = os.path.splitext(os.path.basename(path))[0]
        if doc is None:
            dropped.append((stem, status))
            continue
        m = doc["m"]
        pnnz = len(doc.get("P", {"vals": []})["vals"])
        socs = [c["dim"] for c in doc["cones"] if c["type"] == "soc"]
        backend = "dense" if doc["n"] + m <= DENSE_MAX_SIZE else "sparse"
        name = "ex_%s_%s_n%d_m%d_%s" % (stem, kind_of(pnnz, socs), doc["n"], m, backend)
        with open(os.path.join(args.out_dir, name + ".json"), "w") as f:
            f.write(file_text(doc))
        written.append(name + ".json")

    with open(manifest_path, "w") as f:
        json.dump({"stamp": stamp, "files": written,
                   "dropped": [[str(i), str(s)] for i, s in dropped]}, f, indent=1)
    print("cvxopt_reference: wrote %d problems to %s in %.1f s; %d not written because CVXOPT did "
          "not reach 'optimal'%s" % (len(written), args.out_dir, time.time() - t_start, len(dropped),
                                      (": " + ", ".join("%s (%s)" % d for d in dropped)) if dropped else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
