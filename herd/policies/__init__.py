"""Policies that pick goals or paths for the world (torch-free ones import no torch)."""
