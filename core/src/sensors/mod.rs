//! Instrument models (tension-link transducers, cameras, load cells, laser sensors, trigger).
