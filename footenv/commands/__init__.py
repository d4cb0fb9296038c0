"""Command-line sub-commands: argument parsing and output only, no physics.

Rule: the top face; may import any layer below it, and nothing imports it but ``footenv.cli``.
"""
