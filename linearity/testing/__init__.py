"""What tests and studies compare against: the report's printed values (:mod:`.reference`)."""
