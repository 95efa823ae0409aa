"""Other simulators' formats: MuJoCo MJCF (:mod:`.mjcf`)."""
