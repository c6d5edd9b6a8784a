mod dfim;
