"""The cameras as a protocol-neutral domain: settings, rules and exposures every face shares."""
