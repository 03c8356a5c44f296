"""One module per CLI verb; each exposes a click command named ``command``.

``SHORT_HELP`` is each verb's one-line help, in the order ``sphtest --help`` lists
them. It lives here, not only in the verbs' docstrings, so that listing the verbs
imports none of them (numpy, scipy and matplotlib take most of a second).
"""

SHORT_HELP = {
    "relax": "Make a glass by damped relaxation, or relax a Tipsy file.",
    "ic": "Write a test problem's initial conditions (.tipsy, .par, .json).",
    "check": "Validate a pkdgrav3 parameter file; show effective values.",
    "run": "Run a parameter file on the built-in engine (or another code).",
    "analytic": "Write a problem's exact or reference profile as CSV (and PNG).",
    "compare": "Score snapshots against the exact solution and bounds.",
    "suite": "Run a suite (smoke, convergence, thesis, stability) end to end.",
    "sweep": "Run a grid of parameter overrides, in parallel and resumable.",
    "chart": "Chart a sweep or suite: error against cost, Pareto front, orders.",
    "codes": "List the code drivers, the binaries found and their build options.",
}


def help_if_first_is_h(first) -> None:
    """Show the verb's help for ``sphtest check -h`` and ``sphtest run -h``.

    These verbs take pkdgrav3's flags after FILE.par, and ``-h`` is one of them (the
    Hubble parameter of the 3.3 dialect), so ``-h`` means help only in FILE.par's place.
    """
    if str(first) == "-h":
        import click

        ctx = click.get_current_context()
        click.echo(ctx.get_help())
        ctx.exit(0)
