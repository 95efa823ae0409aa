"""Infrastructure below every layer: errors, files, numbers, interrupts, progress, parallel, Pinocchio."""
