operator:
	- x: [
