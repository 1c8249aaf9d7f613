"""Research tools that sit on both sides of the wire (model/ and clients/), outside the packaged core."""
