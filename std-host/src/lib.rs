//! Host side of ringnet: scenario files, model builders, runs, outputs.
