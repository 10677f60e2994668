"""Input and output: scenario files, results files, VTK."""
