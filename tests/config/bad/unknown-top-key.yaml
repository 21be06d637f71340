# error: unknown-top-key.yaml:3: colour: unknown field `colour`, expected one of `version`
seed: 1
colour: blue
