"""Command-line sub-commands: argument parsing and output only, no physics."""
