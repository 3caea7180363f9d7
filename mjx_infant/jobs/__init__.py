"""What runs for hours: `runfolder` (the run and sweep folder layouts), `checkpoint` (orbax),
`hooks` and `loop` (the develop loop), `develop` (the develop/resume job), `sweep`, `bench` and
`processes` (the processes of a multi-host run)."""
