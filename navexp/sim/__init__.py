"""Running a sweep point in memory: seeds, chunking, the kernel call, the result frame
(:func:`navexp.sim.batch.run_batch`), and what a run needs of the machine (memory plan,
interrupts)."""
