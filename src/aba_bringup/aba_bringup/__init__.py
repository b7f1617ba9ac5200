"""Suite-wide bring-up of the ABA node suite (issue 10, 17): profiles, supervision, systemd service."""
