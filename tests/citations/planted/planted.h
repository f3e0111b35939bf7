// A citation of a section that does not exist (docs/design.md,
// "The missing section"): the checker must fail on it.
