"""The infant body of Table 1 on the paper's floor: `body` (joints, MjSpec builder, crawl posture),
`floor` (eq. 3 mapped onto MuJoCo contacts), `touch` (contact per candidate and limb) and
`infant` (the built `Infant`)."""
