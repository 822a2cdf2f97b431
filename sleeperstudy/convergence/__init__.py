"""``sleeperstudy convergence``: numerical error against run time, one accuracy knob at a time.

``plan`` (knobs, levels, variant configs) <- ``runs`` (store keys, running a level through
``RunStore.run``, wall times and step counts) <- ``study`` (``run_convergence``, judging, result
files); ``warmup`` compiles the kernels before anything is timed.
"""
