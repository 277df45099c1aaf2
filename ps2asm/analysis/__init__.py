"""Numerical reports: error against run time (``accuracy``) and stability on stiff and extreme
cases of the hologram mapping (``stability``, ``extremes``).

    from ps2asm.analysis import accuracy, stability
    report = accuracy.accuracy_report(accuracy.shader_workload(shader, inputs, consts, texs))
    result = stability.sweep(shader, stability.SweepConfig(ns=(2, 3, 5), half_width=16))

The console/JSON/PNG front ends are in ``cli`` (``ps2asm report accuracy|stability``).
"""
