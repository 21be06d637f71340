# An empty configuration: every key takes its default (MODEL.md values).
