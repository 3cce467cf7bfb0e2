//! Runnable examples of ringnet; see `examples/examples/`.
