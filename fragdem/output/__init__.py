"""Writers of the run directory. Writers format and store; they never compute physics."""
