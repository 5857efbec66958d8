//! Benchmarks (see `dembreak bench`): fixed scenes timed over fixed numbers of steps.
