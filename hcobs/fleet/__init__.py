"""Many drives of one road: execution, alignment, fusion and outputs (issue #16).

A placeholder of the fleet-exec branch; the coordinator regenerates this file from
the modules' ``__all__`` at merge. It imports nothing, so ``hcobs.fleet.<module>``
pays only for what it uses.
"""
