"""Flight-test campaigns (sitl.campaign)."""
