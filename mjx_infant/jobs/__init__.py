"""What runs for hours: `runfolder` (the run and sweep folder layouts), `checkpoint` (orbax),
`hooks` and `loop` (the develop loop), `develop` (the develop/resume job), `sweep` and `bench`."""
