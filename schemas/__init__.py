"""The data contract as files: Arrow table schemas (v<N>/), MCAP message schemas (foxglove/, datagen/)."""
