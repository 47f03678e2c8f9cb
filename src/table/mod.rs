//! Lookup tables: validated axes, multilinear interpolation, explicit clamping, CSV.
