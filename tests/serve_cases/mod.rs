//! More of `dicycle serve` from outside: the key registry's choices, the sweep's row
//! events, the bodies for the 3D view, the spatial ride, shutdown on SIGTERM, the report and
//! `--open`.

mod bodies;
mod keys;
mod lifecycle;
mod rows;
mod spatial_ride;
