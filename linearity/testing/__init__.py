"""What tests and studies compare against: the report's printed values (:mod:`.reference`) and
independent Monte-Carlo oracles straight from Pinocchio (:mod:`.oracles`)."""
