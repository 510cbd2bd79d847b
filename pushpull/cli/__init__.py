"""The `pushpull` command: its subcommands, their arguments, and the one place errors are
printed (`main.main`)."""
