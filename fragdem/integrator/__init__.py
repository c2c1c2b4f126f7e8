"""The explicit time integrator: the compiled step loop over the state bundles."""
