"""The paper's figures of merit (P. Gierlak, ICAISC 2012, Section 5; SPEC section 7).

eps_s [rad/s] and eps_lambda [N] over the whole 21 s task; the paper has no run of the hybrid PD.
Every table, summary, report and plot reads them from here, and shows them only beside a run of
the paper's own task (runs/paper_task.py says when that is).
"""

PAPER = {
    "neural": {"eps_s": 0.0363, "eps_lambda": 0.0667},
    "adaptive": {"eps_s": 0.0439, "eps_lambda": 0.0671},
}
"""The paper's Table: per controller, eps_s [rad/s] and eps_lambda [N]."""
