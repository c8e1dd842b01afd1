//! Hostile input: `probes`, one test per mistake found by probing the public API as a user
//! might; `props`, random and extreme values fed to every constructor, setting, query, handler
//! stack and parameter file (fixed proptest seeds). `.ci/run` runs this binary again under a
//! memory cap and a watchdog.

mod belief_props;
mod limits;
mod probes;
mod props;
