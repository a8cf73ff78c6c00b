"""flexarm and the field's other tools: the Gymnasium environments of the benchmark plants (:mod:`.envs`)."""
