# error: two-documents.yaml:4: expected a single YAML document
seed: 1
---
seed: 2
